#include "core/dds/raw_pair.hpp"

#include <fastdds/dds/core/status/PublicationMatchedStatus.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "core/dds/participant.hpp"
#include "core/dds/time.hpp"
#include "idl/ddsrlPubSubTypes.h"

namespace ddsrl::core::dds {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {
// Topic name of its own: the raw pair never mixes with ddsrl's topics.
constexpr const char* kTopic = "ddsrl/bench_raw_experience";

struct Common {
  fdds::DomainParticipant* participant = nullptr;
  fdds::Topic* topic = nullptr;

  Common(const std::string& qos_file, int domain) {
    load_qos_file(qos_file);  // checks the profiles, names the file on error
    participant = fdds::DomainParticipantFactory::get_instance()->create_participant_with_profile(
        static_cast<fdds::DomainId_t>(domain), profile::kParticipant);
    if (participant == nullptr) throw DdsError(qos_file + ": cannot create a participant");
    fdds::TypeSupport type(new msg::ExperiencePubSubType());
    type.register_type(participant);
    topic = participant->create_topic(kTopic, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  }
  ~Common() {
    participant->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant);
  }
};
}  // namespace

struct RawExperienceWriter::Impl : Common {
  fdds::DataWriter* writer = nullptr;
  Impl(const std::string& qos, int domain, const std::string& partition) : Common(qos, domain) {
    fdds::PublisherQos pq = fdds::PUBLISHER_QOS_DEFAULT;
    pq.partition().push_back(partition.c_str());
    fdds::Publisher* pub = participant->create_publisher(pq);
    writer = pub->create_datawriter_with_profile(topic, profile::kExperienceWriter);
    if (writer == nullptr) throw DdsError(qos + ": cannot create the raw experience writer");
  }
};

RawExperienceWriter::RawExperienceWriter(const std::string& qos_file, int domain, const std::string& partition)
    : impl_(std::make_unique<Impl>(qos_file, domain, partition)) {}
RawExperienceWriter::~RawExperienceWriter() = default;

bool RawExperienceWriter::wait_for_reader(std::chrono::steady_clock::time_point deadline) {
  return detail::poll_until(
      [&] {
        fdds::PublicationMatchedStatus s;
        impl_->writer->get_publication_matched_status(s);
        return s.current_count > 0;
      },
      deadline);
}

bool RawExperienceWriter::write(const msg::Experience& chunk, std::chrono::steady_clock::time_point deadline) {
  while (!impl_->writer->write(const_cast<msg::Experience*>(&chunk))) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
  }
  return true;
}

bool RawExperienceWriter::wait_for_acknowledgments(std::chrono::steady_clock::time_point deadline) {
  return impl_->writer->wait_for_acknowledgments(detail::until(deadline)) == ReturnCode_t::RETCODE_OK;
}

struct RawExperienceReader::Impl : Common {
  fdds::DataReader* reader = nullptr;
  Impl(const std::string& qos, int domain, const std::string& partition) : Common(qos, domain) {
    fdds::SubscriberQos sq = fdds::SUBSCRIBER_QOS_DEFAULT;
    sq.partition().push_back(partition.c_str());
    fdds::Subscriber* sub = participant->create_subscriber(sq);
    reader = sub->create_datareader_with_profile(topic, profile::kExperienceReader);
    if (reader == nullptr) throw DdsError(qos + ": cannot create the raw experience reader");
  }
};

RawExperienceReader::RawExperienceReader(const std::string& qos_file, int domain, const std::string& partition)
    : impl_(std::make_unique<Impl>(qos_file, domain, partition)) {}
RawExperienceReader::~RawExperienceReader() = default;

bool RawExperienceReader::wait(std::chrono::milliseconds timeout) {
  return impl_->reader->wait_for_unread_message(detail::until(std::chrono::steady_clock::now() + timeout));
}

bool RawExperienceReader::take(msg::Experience& out) {
  fdds::SampleInfo info;
  while (impl_->reader->take_next_sample(&out, &info) == ReturnCode_t::RETCODE_OK) {
    if (info.valid_data) return true;
  }
  return false;
}

}  // namespace ddsrl::core::dds
