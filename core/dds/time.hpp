// Between std::chrono and Fast DDS's clocks, and polling with a deadline: shared by the
// core/dds sources (participant.cpp, raw_pair.cpp); includes Fast DDS, so never by others.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <fastdds/rtps/common/Time_t.h>
#include <thread>

namespace ddsrl::core::dds::detail {

// The time left until `deadline` as a Fast DDS duration; zero when it has passed.
inline eprosima::fastrtps::Duration_t until(std::chrono::steady_clock::time_point deadline) {
  const auto ns = std::max<std::int64_t>(
      0, std::chrono::duration_cast<std::chrono::nanoseconds>(deadline - std::chrono::steady_clock::now()).count());
  return eprosima::fastrtps::Duration_t(static_cast<std::int32_t>(ns / 1000000000),
                                        static_cast<std::uint32_t>(ns % 1000000000));
}

// Checks `done` every 5 ms until it holds or `deadline` passes; returns whether it held.
// (Fast DDS offers no wait on "n matched"; matching is rare enough that polling costs nothing.)
template <class Done>
bool poll_until(Done done, std::chrono::steady_clock::time_point deadline) {
  while (!done()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

}  // namespace ddsrl::core::dds::detail
