// What a replay table stores: one (possibly n-step) transition, flat floats.
#pragma once

#include <cstdint>
#include <vector>

namespace ddsrl::replay {

using Key = std::uint64_t;

// obs, action (the index as a float for a discrete space), the n-step discounted reward, the
// observation n steps later (the true final observation when the episode ended), and the
// discount to apply to its value: gamma^n, or 0 when the episode terminated within the n
// steps (truncation keeps gamma^m: the learner bootstraps).
struct Transition {
  std::vector<float> obs;
  std::vector<float> action;
  float reward = 0.0f;
  std::vector<float> next_obs;
  float discount = 0.0f;

  bool operator==(const Transition&) const = default;
};

}  // namespace ddsrl::replay
