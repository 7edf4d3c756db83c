// The yardstick of `ddsrl bench transport`: the least code that moves Experience chunks with
// Fast DDS (a DomainParticipant, a DataWriter and a DataReader made from the same profiles,
// no wrappers, no listener), so that the cost of ddsrl's own layer (Participant, Writer,
// Reader, Signal) is measured as a ratio against it on the same payload and QoS file.
#pragma once

#include <chrono>
#include <memory>
#include <string>

#include "idl/ddsrl.h"

namespace ddsrl::core::dds {

class RawExperienceWriter {
 public:
  // Throws DdsError when the profiles do not load.
  RawExperienceWriter(const std::string& qos_file, int domain, const std::string& partition);
  ~RawExperienceWriter();
  bool wait_for_reader(std::chrono::steady_clock::time_point deadline);
  // One DataWriter::write, retried while it times out (a full KEEP_ALL history) and until
  // `deadline`, as any lossless writer must.
  bool write(const msg::Experience& chunk, std::chrono::steady_clock::time_point deadline);
  // Waits until the reader acknowledged everything (samples die with their writer).
  bool wait_for_acknowledgments(std::chrono::steady_clock::time_point deadline);

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

class RawExperienceReader {
 public:
  RawExperienceReader(const std::string& qos_file, int domain, const std::string& partition);
  ~RawExperienceReader();
  // Blocks in DataReader::wait_for_unread_message up to `timeout`; true when data is there.
  bool wait(std::chrono::milliseconds timeout);
  bool take(msg::Experience& out);

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace ddsrl::core::dds
