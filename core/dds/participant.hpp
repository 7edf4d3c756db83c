// The one door to Fast DDS (DESIGN.md, "DDS and QoS"): everything else in ddsrl publishes
// and subscribes through these classes and never includes a Fast DDS header. A Participant is
// made from a QoS profile file; its topics are `ddsrl/<kind>` (one per wire type of
// idl/ddsrl.idl) inside the run's partition, so two runs never see each other even on one
// domain; writers and readers take their QoS from fixed profile names in the same file.
//
// Not thread-safe unless stated: one thread creates and destroys entities. Writer::write and
// Reader::take may be called from different threads on different entities. Writers and
// readers must be destroyed before the Participant that made them.
#pragma once

#include <chrono>
#include <functional>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/dds/signal.hpp"
#include "idl/ddsrl.h"

namespace ddsrl::core::dds {

using Clock = std::chrono::steady_clock;

// A QoS file that does not load, a missing profile, an entity Fast DDS refuses to create:
// the message names the file and the profile.
class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The profile names every QoS file must define (deploy/qos/*.xml).
namespace profile {
inline constexpr const char* kParticipant = "ddsrl.participant";
inline constexpr const char* kExperienceWriter = "ddsrl.experience.writer";
inline constexpr const char* kExperienceReader = "ddsrl.experience.reader";
inline constexpr const char* kParametersWriter = "ddsrl.parameters.writer";
inline constexpr const char* kParametersReader = "ddsrl.parameters.reader";
inline constexpr const char* kRequestWriter = "ddsrl.request.writer";  // SampleRequest, Priorities
inline constexpr const char* kRequestReader = "ddsrl.request.reader";
inline constexpr const char* kReplyWriter = "ddsrl.reply.writer";  // SampleReply
inline constexpr const char* kReplyReader = "ddsrl.reply.reader";
inline constexpr const char* kStatusWriter = "ddsrl.status.writer";  // Status, ReplayProgress
inline constexpr const char* kStatusReader = "ddsrl.status.reader";
inline constexpr const char* kControlWriter = "ddsrl.control.writer";  // Control, Roster
inline constexpr const char* kControlReader = "ddsrl.control.reader";
inline constexpr const char* kGroupWriter = "ddsrl.group.writer";  // Gradient, LearnerState
inline constexpr const char* kGroupReader = "ddsrl.group.reader";
}  // namespace profile

// Loads `qos_file` into Fast DDS and checks that it defines every profile above. A process
// uses one QoS file: loading the same path again does nothing, another path throws. Throws
// DdsError naming the file and the first missing profile. Thread-safe.
void load_qos_file(const std::string& qos_file);

template <class T>
class Writer;
template <class T>
class Reader;

// The largest domain id Fast DDS 2.9 can serve: it derives every port from it (7400 + 250 x
// domain + offsets + 2 x participant id), and from 232 on they no longer fit in 16 bits.
inline constexpr int kMaxDomain = 231;

// Why `domain` cannot host `participants` participants of one host ("" when it can): a port
// would pass 65535.
std::string domain_problem(int domain, int participants);

// Why `run` cannot be a run name ("" when it can): run names are DDS partitions, and partitions
// match wildcards ('*', '?', '[...]'), so a name must be 1..64 of [A-Za-z0-9._-], not starting
// with '.' or '-': it can neither reach into another run nor a folder outside runs/.
std::string run_name_problem(const std::string& run);

// The topic of a type that is not split over replay shards (Participant::writer, reader).
constexpr int kUnsharded = -1;

// Which of a type's topics an entity is on: the type's own (ddsrl/<kind>), one replay shard's
// (ddsrl/<kind>/shard-<r>, core/replay_shards.hpp: made from the shard's number, so that
// `writer<T>(profile, shard)` reads as it did), or one learner's (ddsrl/<kind>/learner-<k>:
// the sample replies of learner k of fleet.learners, which reach no other learner).
struct Subtopic {
  Subtopic(int shard = kUnsharded);  // NOLINT(google-explicit-constructor): a shard number is a subtopic
  static Subtopic learner(int index);
  std::string suffix;  // "" (the type's own), "/shard-<r>" or "/learner-<k>"
};

// The topic name of `name` ("ddsrl/experience") on `subtopic` (kUnsharded: `name` itself).
std::string sharded_topic(const char* name, const Subtopic& subtopic);

struct ParticipantOptions {
  std::string qos_file;
  int domain = 0;       // 0..kMaxDomain
  std::string run;      // the partition
  std::string name;     // shown by DDS tools, e.g. "actor-2"
  // An observer of every run of the domain (ddsrl top without --run): the partition is "*",
  // which matches every run's partition, and `run` must be empty. Such a participant creates
  // readers only; writer() throws, so that nothing can be published into every run at once.
  bool all_runs = false;
  // DDS Security (core/dds/keystore.hpp): a keystore folder of `ddsrl security init` and the
  // identity in it (a role of kRoles); "" for none. With one, the participant joins only
  // participants of the same identity CA, may publish and subscribe only what its signed
  // permissions allow, and everything it sends is encrypted (governance.xml).
  std::string security{};  // (initializers here keep -Wmissing-field-initializers quiet at
  std::string identity{};  // the aggregate initializations that leave these out)
  // false: the profile's shared-memory transports are left out (when another transport
  // remains), so this participant talks over UDP only. For a process restarted after its
  // predecessor was SIGKILLed: it would get the dead one's participant id and so its SHM port,
  // which Fast DDS 2.9 finds abandoned, deletes and creates anew, while its peers keep writing
  // into the old segment they have mapped (eProsima/Fast-DDS#4728): matched, but deaf, for
  // tens of seconds (seen here: a restarted learner whose requests the replay never heard).
  bool shared_memory = true;
};

class Participant {
 public:
  // Loads the QoS file and creates the participant from its `ddsrl.participant` profile.
  // Throws DdsError on failure, and for a domain or run name that domain_problem() or
  // run_name_problem() refuses (or a run name given with all_runs), and for a keystore that
  // keystore_problem() refuses (naming the file).
  explicit Participant(const ParticipantOptions& options);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  const ParticipantOptions& options() const { return options_; }

  // With DDS Security: the participants discovered at least `older_than` ago whose
  // authentication handshake with this one has neither succeeded nor failed, by the name they
  // announce and their GUID prefix. Fast DDS 2.9 now and then leaves the handshake of two
  // participants that start together open for good (no error, no retry, nothing of theirs ever
  // matches); a handshake takes well under a second, so one open after seconds is that stall,
  // and only a new participant (a new GUID, a new handshake) gets out of it. Empty without
  // security. Thread-safe.
  std::vector<std::string> stalled_handshakes(std::chrono::steady_clock::duration older_than) const;
  // For a caller that gives up on this participant for a new one when a handshake stalls
  // (`ddsrl control`, `top`, a bench writer): "" when no handshake has been open `older_than`,
  // else why, naming the first such peer, for its log line. Thread-safe.
  std::string handshake_stall(std::chrono::seconds older_than) const;

  // A writer of T on topic ddsrl/<kind of T> in the run's partition with the QoS of
  // `profile_name`; on a `subtopic` of a shard, ddsrl/<kind of T>/shard-<shard>: the topics of
  // one replay shard of several (core/replay_shards.hpp), so that each shard's readers get only
  // their own actors' experience and their own learners' requests (of a learner, likewise:
  // only its own replies). Throws DdsError when the
  // profile is missing or Fast DDS refuses (with security: also when the identity's
  // permissions do not allow publishing T).
  template <class T>
  std::unique_ptr<Writer<T>> writer(const std::string& profile_name, const Subtopic& subtopic = {});

  // A reader, likewise. When `signal` is given (it must outlive the reader), it is notified
  // whenever data arrives.
  template <class T>
  std::unique_ptr<Reader<T>> reader(const std::string& profile_name, Signal* signal = nullptr, const Subtopic& subtopic = {});

  struct Impl;

 private:
  ParticipantOptions options_;
  std::unique_ptr<Impl> impl_;
};

template <class T>
class Writer {
 public:
  ~Writer();
  // Publishes `sample`. A reliable KEEP_ALL writer whose readers are behind blocks for the
  // profile's max_blocking_time and then fails; write() retries until `deadline` and returns
  // false only when it passed (the sample was not sent). Thread-safe.
  bool write(const T& sample, Clock::time_point deadline);
  // Readers currently matched. Thread-safe.
  int matched() const;
  // Waits until at least `count` readers are matched or `deadline` passes; returns whether
  // they are.
  bool wait_for_matched(int count, Clock::time_point deadline) const;
  // Waits until every matched reader acknowledged every sample written (reliable profiles)
  // or `deadline` passes; returns whether they did. Call before destroying a writer whose
  // last samples matter (a stop command): samples die with their writer.
  bool wait_for_acknowledgments(Clock::time_point deadline) const;

  struct Impl;
  explicit Writer(std::unique_ptr<Impl> impl);

 private:
  std::unique_ptr<Impl> impl_;
};

template <class T>
class Reader {
 public:
  ~Reader();
  // Takes the oldest unread sample into `out`; returns false (and leaves `out` alone) when
  // there is none. Never blocks. Thread-safe.
  bool take(T& out);
  // Takes up to `max` samples at once (one lock of the reader's history instead of one per
  // sample, which the transport's threads contend for) and calls `each(sample, sent)` on every
  // valid one in order, `sent` the writer's source timestamp of the sample (the system clock of
  // the writer's host: comparable with this host's only where their clocks are synced). The samples are the reader's own, lent for the call:
  // `each` may modify or move from them and must not keep references. Returns how many samples
  // it took (valid or not). An exception from `each` propagates after the loan is returned;
  // the samples it had not reached are lost. Thread-safe.
  std::size_t take_each(std::size_t max, const std::function<void(T&, std::chrono::system_clock::time_point)>& each);
  // Writers currently matched.
  int matched() const;
  bool wait_for_matched(int count, Clock::time_point deadline) const;

  struct Impl;
  explicit Reader(std::unique_ptr<Impl> impl);

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace ddsrl::core::dds
