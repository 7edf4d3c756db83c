// The off-policy experience types replay tables store and learners consume: one (possibly
// n-step) transition in flat floats, and a sampled item with what importance weights need.
#pragma once

#include <cstdint>
#include <vector>

namespace ddsrl::core {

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

// One environment step as an actor saw it, before any n-step processing; `stream` is the
// env's index within its actor (n-step returns are computed per stream).
struct EnvStep {
  int stream = 0;
  std::vector<float> obs;
  float action = 0.0f;  // a discrete index
  float reward = 0.0f;
  std::vector<float> next_obs;  // the true final observation when the episode ended
  bool terminated = false;
  bool truncated = false;
};

struct SampledItem {
  Key key = 0;
  double probability = 0.0;  // of this item being picked, for importance weights
  std::int64_t table_size = 0;
  Transition item;
};

}  // namespace ddsrl::core
