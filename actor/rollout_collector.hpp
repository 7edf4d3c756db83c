// The actor's inner loop for on-policy learning: batched inference over K environments,
// sampling from the policy, and a Rollout of T steps with everything GAE needs.
#pragma once

#include <deque>
#include <random>

#include "core/policy.hpp"
#include "core/rollout.hpp"
#include "envs/vector_env.hpp"

namespace ddsrl::actor {

class RolloutCollector {
 public:
  // `env` and `policy` must outlive the collector; env.reset() is called here with `seed`.
  RolloutCollector(envs::VectorEnv& env, core::ActorCritic& policy, int steps, std::uint64_t seed);

  // Steps every env `steps` times with the current policy and fills `out`.
  void collect(core::Rollout& out);

  long env_steps() const { return env_steps_; }
  long episodes() const { return episodes_; }
  // Returns of the most recently finished episodes, newest last (at most 100).
  const std::deque<double>& recent_returns() const { return recent_returns_; }

 private:
  envs::VectorEnv& env_;
  core::ActorCritic& policy_;
  int steps_;
  std::mt19937_64 rng_;
  long env_steps_ = 0, episodes_ = 0;
  std::deque<double> recent_returns_;
  // Scratch, reused across collects.
  std::vector<int> discrete_;
  Eigen::MatrixXf continuous_, final_obs_;
  Eigen::VectorXf log_prob_, value_, final_value_;
};

}  // namespace ddsrl::actor
