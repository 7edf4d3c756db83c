#include "core/dds/participant.hpp"

#include <fastdds/dds/core/status/PublicationMatchedStatus.hpp>
#include <fastdds/dds/core/status/SubscriptionMatchedStatus.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/publisher/qos/PublisherQos.hpp>
#include <fastdds/dds/core/LoanableSequence.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/subscriber/qos/SubscriberQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <algorithm>
#include <chrono>
#include <map>
#include <mutex>
#include <sstream>
#include <vector>

#include "core/dds/keystore.hpp"
#include "core/dds/safe_type_support.hpp"
#include "core/dds/test_transport.hpp"
#include "core/dds/time.hpp"
#include "core/log.hpp"
#include "core/quoted.hpp"
#include "idl/ddsrlPubSubTypes.h"

namespace ddsrl::core::dds {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {

// Wire type -> its generated type support and topic kind.
template <class T>
struct Topic;
template <>
struct Topic<msg::Experience> {
  using Support = SafeTypeSupport<msg::ExperiencePubSubType>;
  static constexpr const char* kName = "ddsrl/experience";
};
template <>
struct Topic<msg::Parameters> {
  using Support = SafeTypeSupport<msg::ParametersPubSubType>;
  static constexpr const char* kName = "ddsrl/parameters";
};
template <>
struct Topic<msg::SampleRequest> {
  using Support = SafeTypeSupport<msg::SampleRequestPubSubType>;
  static constexpr const char* kName = "ddsrl/sample_request";
};
template <>
struct Topic<msg::SampleReply> {
  using Support = SafeTypeSupport<msg::SampleReplyPubSubType>;
  static constexpr const char* kName = "ddsrl/sample_reply";
};
template <>
struct Topic<msg::Priorities> {
  using Support = SafeTypeSupport<msg::PrioritiesPubSubType>;
  static constexpr const char* kName = "ddsrl/priorities";
};
template <>
struct Topic<msg::Status> {
  using Support = SafeTypeSupport<msg::StatusPubSubType>;
  static constexpr const char* kName = "ddsrl/status";
};
template <>
struct Topic<msg::ReplayProgress> {
  using Support = SafeTypeSupport<msg::ReplayProgressPubSubType>;
  static constexpr const char* kName = "ddsrl/progress";
};
template <>
struct Topic<msg::Roster> {
  using Support = SafeTypeSupport<msg::RosterPubSubType>;
  static constexpr const char* kName = "ddsrl/roster";
};
template <>
struct Topic<msg::Gradient> {
  using Support = SafeTypeSupport<msg::GradientPubSubType>;
  static constexpr const char* kName = "ddsrl/gradient";
};
template <>
struct Topic<msg::LearnerState> {
  using Support = SafeTypeSupport<msg::LearnerStatePubSubType>;
  static constexpr const char* kName = "ddsrl/learner_state";
};
template <>
struct Topic<msg::Control> {
  using Support = SafeTypeSupport<msg::ControlPubSubType>;
  static constexpr const char* kName = "ddsrl/control";
};

// With security, the likely reason an entity is refused: the identity's permissions.
std::string refusal_hint(const ParticipantOptions& o, const char* verb) {
  if (o.security.empty()) return "";
  return " (or identity '" + o.identity + "' may not " + verb + " it: " + o.security + "/" + o.identity +
         "/permissions.xml)";
}

std::mutex& loaded_mutex() {
  static std::mutex m;
  return m;
}

constexpr const char* kWriterProfiles[] = {profile::kExperienceWriter, profile::kParametersWriter,
                                           profile::kRequestWriter,    profile::kReplyWriter,
                                           profile::kStatusWriter,     profile::kControlWriter,
                                           profile::kGroupWriter};
constexpr const char* kReaderProfiles[] = {profile::kExperienceReader, profile::kParametersReader,
                                           profile::kRequestReader,    profile::kReplyReader,
                                           profile::kStatusReader,     profile::kControlReader,
                                           profile::kGroupReader};

// Fast DDS's own log lines (its default consumer writes them to stdout, colored) go into this
// process's log instead, on stderr: stdout is a command's output (`top --once --json` prints
// one JSON object there, and a Fast DDS error printed after it broke its last line), and the
// lines belong beside ours in a role's log file. Fast DDS calls Consume() from its logging
// thread; core::log is thread-safe.
class FastDdsLogBridge final : public fdds::LogConsumer {
 public:
  void Consume(const fdds::Log::Entry& e) override {
    const log::Level level = e.kind == fdds::Log::Kind::Error     ? log::Level::kError
                             : e.kind == fdds::Log::Kind::Warning ? log::Level::kWarn
                                                                  : log::Level::kDebug;
    log::write(level, "Fast DDS [" + std::string(e.context.category ? e.context.category : "") + "] " + e.message);
  }
};

void route_fastdds_log() {
  static std::once_flag once;
  std::call_once(once, [] {
    // core::log's state, a function-local static, made now so that it is destroyed after the
    // participant factory, whose destructor drains Fast DDS's queue through Consume().
    (void)log::level();
    fdds::Log::ClearConsumers();
    fdds::Log::RegisterConsumer(std::make_unique<FastDdsLogBridge>());
  });
}

}  // namespace

void load_qos_file(const std::string& qos_file) {
  route_fastdds_log();  // the XML parser logs its errors
  std::lock_guard<std::mutex> lock(loaded_mutex());
  // Fast DDS keeps profiles in one process-wide registry keyed by name, so a second file
  // with the same profile names cannot be loaded beside the first.
  static std::string loaded;
  if (loaded == qos_file) return;
  if (!loaded.empty()) {
    throw DdsError(qos_file + ": this process already uses the QoS profiles of " + loaded +
                   "; Fast DDS allows one file per process");
  }
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  if (factory->load_XML_profiles_file(qos_file) != ReturnCode_t::RETCODE_OK) {
    throw DdsError(qos_file + ": not a loadable Fast DDS profile file (missing, unreadable or invalid XML; "
                              "Fast DDS's log above says where)");
  }
  // Profiles of one file may shadow another's: after loading, every name must resolve.
  fdds::DomainParticipantQos participant_qos;
  if (factory->get_participant_qos_from_profile(profile::kParticipant, participant_qos) != ReturnCode_t::RETCODE_OK) {
    throw DdsError(qos_file + ": no participant profile named '" + profile::kParticipant + "'");
  }
  // Writer and reader profiles can only be looked up through an entity; a disabled
  // participant on domain 0 costs nothing on the wire.
  fdds::DomainParticipantFactoryQos factory_qos;
  factory->get_qos(factory_qos);
  const bool autoenable = factory_qos.entity_factory().autoenable_created_entities;
  factory_qos.entity_factory().autoenable_created_entities = false;
  factory->set_qos(factory_qos);
  fdds::DomainParticipant* probe = factory->create_participant(0, participant_qos);
  factory_qos.entity_factory().autoenable_created_entities = autoenable;
  factory->set_qos(factory_qos);
  if (probe == nullptr) throw DdsError(qos_file + ": profile '" + profile::kParticipant + "' is refused by Fast DDS");
  std::string missing;
  fdds::Publisher* publisher = probe->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  fdds::Subscriber* subscriber = probe->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  for (const char* name : kWriterProfiles) {
    fdds::DataWriterQos qos;
    if (missing.empty() && publisher->get_datawriter_qos_from_profile(name, qos) != ReturnCode_t::RETCODE_OK) {
      missing = name;
    }
  }
  for (const char* name : kReaderProfiles) {
    fdds::DataReaderQos qos;
    if (missing.empty() && subscriber->get_datareader_qos_from_profile(name, qos) != ReturnCode_t::RETCODE_OK) {
      missing = name;
    }
  }
  probe->delete_contained_entities();
  factory->delete_participant(probe);
  if (!missing.empty()) throw DdsError(qos_file + ": no profile named '" + missing + "'");
  loaded = qos_file;
}

// Says in the log which participants this one discovered, lost and (with DDS Security)
// authenticated or refused, and keeps which handshakes are still open: Fast DDS 2.9 sometimes
// never finishes the handshake of a pair of participants that start together (no error, no
// retry; README "Security"), and only a new participant gets out of it
// (Participant::stalled_handshakes). Called on Fast DDS's threads, read by the owner's.
class PeerLog : public fdds::DomainParticipantListener {
 public:
  using Clock = std::chrono::steady_clock;
  using Prefix = eprosima::fastrtps::rtps::GuidPrefix_t;

  void on_participant_discovery(fdds::DomainParticipant*, eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
    const Prefix& id = info.info.m_guid.guidPrefix;
    std::lock_guard lock(mutex_);
    switch (info.status) {
      case Status::DISCOVERED_PARTICIPANT: {
        Peer& p = peers_[id];
        p.name = info.info.m_participantName.to_string();
        log::debug() << "discovered participant " << describe(id, p);
        break;
      }
      case Status::REMOVED_PARTICIPANT:
      case Status::DROPPED_PARTICIPANT:
        if (const auto it = peers_.find(id); it != peers_.end()) {
          log::debug() << "lost participant " << describe(id, it->second);
          peers_.erase(it);
        }
        break;
      default:
        break;
    }
  }
#if HAVE_SECURITY
  void onParticipantAuthentication(fdds::DomainParticipant*,
                                   eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::ParticipantAuthenticationInfo;
    const Prefix& id = info.guid.guidPrefix;
    std::lock_guard lock(mutex_);
    Peer& p = peers_[id];
    if (info.status == Status::AUTHORIZED_PARTICIPANT) {
      p.handshake = Handshake::kDone;
      log::debug() << "DDS Security: authenticated participant " << describe(id, p);
    } else {
      p.handshake = Handshake::kFailed;
      // Anyone on the domain can make this happen: one line per 10 s at most.
      ++failed_;
      const auto now = Clock::now();
      if (now >= next_failure_line_) {
        next_failure_line_ = now + std::chrono::seconds(10);
        log::warn() << "DDS Security: participant " << describe(id, p) << " failed authentication: nothing will match it ("
                    << failed_ << " so far)";
      }
    }
  }
#endif

  // Peers discovered at least `older_than` ago whose handshake neither succeeded nor failed.
  std::vector<std::string> open_handshakes(Clock::duration older_than) {
    std::vector<std::string> out;
    const auto now = Clock::now();
    std::lock_guard lock(mutex_);
    for (const auto& [id, p] : peers_) {
      if (p.handshake == Handshake::kOpen && now - p.discovered >= older_than) out.push_back(describe(id, p));
    }
    return out;
  }

 private:
  enum class Handshake { kOpen, kDone, kFailed };
  struct Peer {
    std::string name;  // as it announced itself: not authenticated, for messages only
    Clock::time_point discovered = Clock::now();
    Handshake handshake = Handshake::kOpen;
  };
  // "actor-2 (01.0f.4c...)" once the name is known, the GUID prefix alone before.
  static std::string describe(const Prefix& id, const Peer& p) {
    std::ostringstream out;
    if (!p.name.empty()) out << p.name << " (";
    out << id;
    if (!p.name.empty()) out << ")";
    return out.str();
  }
  std::mutex mutex_;
  std::uint64_t failed_ = 0;
  Clock::time_point next_failure_line_{};
  // The peers alive now (erased when Fast DDS drops them): as many as Fast DDS itself keeps.
  std::map<Prefix, Peer> peers_;
};

struct Participant::Impl {
  PeerLog peer_log;  // before participant: it must outlive it
  fdds::DomainParticipant* participant = nullptr;
  fdds::Publisher* publisher = nullptr;
  fdds::Subscriber* subscriber = nullptr;
  std::mutex mutex;
  std::map<std::string, fdds::Topic*> topics;

  template <class T>
  fdds::Topic* topic(const std::string& name) {
    std::lock_guard<std::mutex> lock(mutex);
    auto it = topics.find(name);
    if (it != topics.end()) return it->second;
    fdds::TypeSupport type(new typename Topic<T>::Support());
    type.register_type(participant);  // once per type; a second call for another shard is a no-op
    fdds::Topic* t = participant->create_topic(name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    if (t == nullptr) throw DdsError("cannot create topic " + name);
    topics.emplace(name, t);
    return t;
  }
};

Subtopic::Subtopic(int shard) {
  if (shard >= 0) suffix = "/shard-" + std::to_string(shard);
}

Subtopic Subtopic::learner(int index) {
  Subtopic s;
  if (index < 0) throw std::invalid_argument("a learner's subtopic needs an index of 0 or more");
  s.suffix = "/learner-" + std::to_string(index);
  return s;
}

std::string sharded_topic(const char* name, const Subtopic& subtopic) { return std::string(name) + subtopic.suffix; }

std::string domain_problem(int domain, int participants) {
  if (domain < 0 || domain > kMaxDomain) {
    return "domain " + std::to_string(domain) + " is outside 0.." + std::to_string(kMaxDomain) +
           ": Fast DDS derives its ports from the domain id (7400 + 250 x domain + ...), and above " +
           std::to_string(kMaxDomain) + " they pass 65535";
  }
  const long last_port = 7400L + 250L * domain + 11 + 2L * (participants - 1);
  if (last_port > 65535) {
    return "domain " + std::to_string(domain) + " cannot host " + std::to_string(participants) +
           " participants on one host: the last one's port, " + std::to_string(last_port) + ", would pass 65535";
  }
  return "";
}

std::string run_name_problem(const std::string& run) {
  const auto allowed = [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' || c == '_' ||
           c == '-';
  };
  // A hostile name can be megabytes: the message quotes its start only.
  const std::string quoted = "run name '" + core::quoted(run, 64) + "'";
  if (run.empty() || run.size() > 64) return quoted + ": 1 to 64 characters";
  for (char c : run) {
    if (!allowed(c)) {
      return quoted + ": only letters, digits, '.', '_' and '-' (DDS partitions match wildcards, and " +
             "the name is a folder under runs/)";
    }
  }
  if (run[0] == '.' || run[0] == '-') return quoted + ": must not start with '.' or '-'";
  return "";
}

namespace {

// Drops the SHM transports of `qos` unless they are all it has (then it could reach nobody).
void without_shared_memory(fdds::DomainParticipantQos& qos) {
  auto& transports = qos.transport().user_transports;
  const auto is_shm = [](const auto& t) {
    return dynamic_cast<const eprosima::fastdds::rtps::SharedMemTransportDescriptor*>(t.get()) != nullptr;
  };
  const auto shm = std::count_if(transports.begin(), transports.end(), is_shm);
  if (shm == 0) return;
  if (shm == static_cast<long>(transports.size())) {
    log::warn() << "the QoS profile has only shared-memory transports: this restarted process keeps them";
    return;
  }
  std::erase_if(transports, is_shm);
}

}  // namespace

Participant::Participant(const ParticipantOptions& options) : options_(options), impl_(std::make_unique<Impl>()) {
  route_fastdds_log();
  if (options.all_runs) {
    if (!options.run.empty()) throw DdsError("a participant of all runs takes no run name ('" + options.run + "')");
  } else if (const std::string why = run_name_problem(options.run); !why.empty()) {
    throw DdsError(why);
  }
  if (const std::string why = domain_problem(options.domain, 1); !why.empty()) throw DdsError(why);
  const std::string partition = options.all_runs ? "*" : options.run;
  load_qos_file(options.qos_file);
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos qos;
  factory->get_participant_qos_from_profile(profile::kParticipant, qos);
  if (!options.name.empty()) qos.name(options.name);
  if (!options.shared_memory) without_shared_memory(qos);
  if (const int drop = apply_test_transport(qos); drop > 0) {
    log::warn() << "TEST TRANSPORT: UDPv4 dropping " << drop << "% of data messages (DDSRL_TEST_UDP_DROP_PERCENT)";
  }
  if (apply_handshake_stall(qos, options.name)) {
    log::warn() << "TEST TRANSPORT: UDPv4 sending no DDS Security handshake message (DDSRL_TEST_STALL_HANDSHAKE)";
  }
  if (!options.security.empty()) {
    if (options.identity.empty()) throw DdsError(options.security + ": a secure participant needs an identity");
    // Fast DDS would only log that the participant could not be created: check first.
    if (const std::string why = keystore_problem(options.security, options.identity); !why.empty()) {
      throw DdsError("DDS Security: " + why);
    }
    if (const std::string why = keystore_identity_mismatch(options.security, options.identity); !why.empty()) {
      log::warn() << "DDS Security: " << why;
    }
    for (const auto& [name, value] : security_properties(options.security, options.identity)) {
      qos.properties().properties().emplace_back(name, value);
    }
  }
  // StatusMask::none(): the listener hears discovery and authentication, never an endpoint's
  // data or matches (those go to the endpoints' own listeners).
  impl_->participant = factory->create_participant(static_cast<fdds::DomainId_t>(options.domain), qos,
                                                   &impl_->peer_log, fdds::StatusMask::none());
  if (impl_->participant == nullptr) {
    throw DdsError(options.qos_file + ": profile '" + profile::kParticipant + "' could not create a participant on domain " +
                   std::to_string(options.domain) +
                   (options.security.empty() ? std::string()
                                             : " with identity '" + options.identity + "' of keystore " + options.security +
                                                   " (its permissions must grant this domain; Fast DDS's log above says more)"));
  }
  fdds::PublisherQos pub_qos = fdds::PUBLISHER_QOS_DEFAULT;
  pub_qos.partition().push_back(partition.c_str());
  impl_->publisher = impl_->participant->create_publisher(pub_qos);
  fdds::SubscriberQos sub_qos = fdds::SUBSCRIBER_QOS_DEFAULT;
  sub_qos.partition().push_back(partition.c_str());
  impl_->subscriber = impl_->participant->create_subscriber(sub_qos);
  if (impl_->publisher == nullptr || impl_->subscriber == nullptr) {
    throw DdsError("cannot create the publisher/subscriber for partition '" + options.run + "'");
  }
}

std::vector<std::string> Participant::stalled_handshakes(std::chrono::steady_clock::duration older_than) const {
  if (options_.security.empty()) return {};
  return impl_->peer_log.open_handshakes(older_than);
}

std::string Participant::handshake_stall(std::chrono::seconds older_than) const {
  const std::vector<std::string> open = stalled_handshakes(older_than);
  if (open.empty()) return "";
  return "the DDS Security handshake with " + open.front() + " has been open for " + std::to_string(older_than.count()) +
         " s (Fast DDS 2.9 stalls so now and then): a new participant";
}

Participant::~Participant() {
  if (impl_->participant == nullptr) return;
  impl_->participant->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(impl_->participant);
}

// ---- Writer ----

template <class T>
struct Writer<T>::Impl {
  fdds::Publisher* publisher = nullptr;
  fdds::DataWriter* writer = nullptr;
};

template <class T>
Writer<T>::Writer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

template <class T>
Writer<T>::~Writer() {
  impl_->publisher->delete_datawriter(impl_->writer);
}

template <class T>
bool Writer<T>::write(const T& sample, Clock::time_point deadline) {
  // write() takes a non-const pointer but does not modify the sample.
  void* data = const_cast<T*>(&sample);
  while (!impl_->writer->write(data)) {
    if (Clock::now() >= deadline) return false;
  }
  return true;
}

template <class T>
int Writer<T>::matched() const {
  fdds::PublicationMatchedStatus status;
  impl_->writer->get_publication_matched_status(status);
  return status.current_count;
}

template <class T>
bool Writer<T>::wait_for_matched(int count, Clock::time_point deadline) const {
  return detail::poll_until([&] { return matched() >= count; }, deadline);
}

template <class T>
bool Writer<T>::wait_for_acknowledgments(Clock::time_point deadline) const {
  return impl_->writer->wait_for_acknowledgments(detail::until(deadline)) == ReturnCode_t::RETCODE_OK;
}

template <class T>
std::unique_ptr<Writer<T>> Participant::writer(const std::string& profile_name, const Subtopic& subtopic) {
  const std::string name = sharded_topic(Topic<T>::kName, subtopic);
  if (options_.all_runs) throw DdsError("a participant of all runs only reads (no writer of " + name + ")");
  fdds::Topic* topic = impl_->topic<T>(name);
  fdds::DataWriterQos qos;
  if (impl_->publisher->get_datawriter_qos_from_profile(profile_name, qos) != ReturnCode_t::RETCODE_OK) {
    throw DdsError(options_.qos_file + ": no profile named '" + profile_name + "'");
  }
  auto impl = std::make_unique<typename Writer<T>::Impl>();
  impl->publisher = impl_->publisher;
  impl->writer = impl_->publisher->create_datawriter(topic, qos);
  if (impl->writer == nullptr) {
    throw DdsError(options_.qos_file + ": profile '" + profile_name + "' is refused for topic " + name +
                   refusal_hint(options_, "publish"));
  }
  return std::make_unique<Writer<T>>(std::move(impl));
}

// ---- Reader ----

namespace {
class NotifyListener : public fdds::DataReaderListener {
 public:
  explicit NotifyListener(Signal* signal) : signal_(signal) {}
  void on_data_available(fdds::DataReader*) override { signal_->notify(); }
  void on_subscription_matched(fdds::DataReader*, const fdds::SubscriptionMatchedStatus&) override {
    signal_->notify();
  }

 private:
  Signal* signal_;
};
}  // namespace

template <class T>
struct Reader<T>::Impl {
  fdds::Subscriber* subscriber = nullptr;
  fdds::DataReader* reader = nullptr;
  std::unique_ptr<NotifyListener> listener;
};

template <class T>
Reader<T>::Reader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

template <class T>
Reader<T>::~Reader() {
  impl_->subscriber->delete_datareader(impl_->reader);
}

namespace {
std::chrono::system_clock::time_point sent_at(const fdds::SampleInfo& info) {
  return std::chrono::system_clock::time_point(
      std::chrono::duration_cast<std::chrono::system_clock::duration>(std::chrono::nanoseconds(info.source_timestamp.to_ns())));
}
}  // namespace

template <class T>
bool Reader<T>::take(T& out) {
  fdds::SampleInfo info;
  // Skip disposals and unregistrations (no data) until a valid sample or none is left.
  while (impl_->reader->take_next_sample(&out, &info) == ReturnCode_t::RETCODE_OK) {
    if (info.valid_data) return true;
  }
  return false;
}

template <class T>
std::size_t Reader<T>::take_each(std::size_t max, const std::function<void(T&, std::chrono::system_clock::time_point)>& each) {
  if (max == 0) return 0;
  fdds::LoanableSequence<T> data;
  fdds::SampleInfoSeq infos;
  if (impl_->reader->take(data, infos, static_cast<std::int32_t>(std::min<std::size_t>(max, 1 << 20))) !=
      ReturnCode_t::RETCODE_OK) {
    return 0;  // RETCODE_NO_DATA
  }
  struct Loan {
    fdds::DataReader* reader;
    fdds::LoanableSequence<T>& data;
    fdds::SampleInfoSeq& infos;
    ~Loan() { reader->return_loan(data, infos); }
  } loan{impl_->reader, data, infos};
  const std::size_t n = static_cast<std::size_t>(data.length());
  for (std::size_t i = 0; i < n; ++i) {
    const auto k = static_cast<fdds::LoanableCollection::size_type>(i);
    if (infos[k].valid_data) each(data[k], sent_at(infos[k]));
  }
  return n;
}

template <class T>
int Reader<T>::matched() const {
  fdds::SubscriptionMatchedStatus status;
  impl_->reader->get_subscription_matched_status(status);
  return status.current_count;
}

template <class T>
bool Reader<T>::wait_for_matched(int count, Clock::time_point deadline) const {
  return detail::poll_until([&] { return matched() >= count; }, deadline);
}

template <class T>
std::unique_ptr<Reader<T>> Participant::reader(const std::string& profile_name, Signal* signal, const Subtopic& subtopic) {
  const std::string name = sharded_topic(Topic<T>::kName, subtopic);
  fdds::Topic* topic = impl_->topic<T>(name);
  fdds::DataReaderQos qos;
  if (impl_->subscriber->get_datareader_qos_from_profile(profile_name, qos) != ReturnCode_t::RETCODE_OK) {
    throw DdsError(options_.qos_file + ": no profile named '" + profile_name + "'");
  }
  auto impl = std::make_unique<typename Reader<T>::Impl>();
  impl->subscriber = impl_->subscriber;
  if (signal != nullptr) impl->listener = std::make_unique<NotifyListener>(signal);
  fdds::StatusMask mask = fdds::StatusMask::data_available();
  mask << fdds::StatusMask::subscription_matched();
  impl->reader = impl_->subscriber->create_datareader(topic, qos, impl->listener.get(), mask);
  if (impl->reader == nullptr) {
    throw DdsError(options_.qos_file + ": profile '" + profile_name + "' is refused for topic " + name +
                   refusal_hint(options_, "subscribe to"));
  }
  return std::make_unique<Reader<T>>(std::move(impl));
}

#define DDSRL_INSTANTIATE(T)                                                                  \
  template class Writer<T>;                                                                   \
  template class Reader<T>;                                                                   \
  template std::unique_ptr<Writer<T>> Participant::writer<T>(const std::string&, const Subtopic&); \
  template std::unique_ptr<Reader<T>> Participant::reader<T>(const std::string&, Signal*, const Subtopic&);

DDSRL_INSTANTIATE(msg::Experience)
DDSRL_INSTANTIATE(msg::Parameters)
DDSRL_INSTANTIATE(msg::SampleRequest)
DDSRL_INSTANTIATE(msg::SampleReply)
DDSRL_INSTANTIATE(msg::Priorities)
DDSRL_INSTANTIATE(msg::Status)
DDSRL_INSTANTIATE(msg::ReplayProgress)
DDSRL_INSTANTIATE(msg::Roster)
DDSRL_INSTANTIATE(msg::Control)
DDSRL_INSTANTIATE(msg::Gradient)
DDSRL_INSTANTIATE(msg::LearnerState)
#undef DDSRL_INSTANTIATE

}  // namespace ddsrl::core::dds
