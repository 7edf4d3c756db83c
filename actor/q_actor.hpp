// The actor's inner loop for value-based learning: batched Q inference over K environments
// and epsilon-greedy exploration. It hands out raw steps per environment stream; the replay
// side turns them into n-step transitions.
#pragma once

#include <deque>
#include <random>
#include <vector>

#include "core/nn/mlp.hpp"
#include "core/transition.hpp"
#include "envs/vector_env.hpp"

namespace ddsrl::actor {

class QActor {
 public:
  // `env` (discrete actions) and `q` must outlive the actor; env.reset() is called with `seed`.
  // `dueling` says how to read q's output (Q = V + A - mean(A) from 1 + A outputs).
  QActor(envs::VectorEnv& env, const core::nn::Mlp<float>& q, bool dueling, std::uint64_t seed);

  // Maps observations affinely to obs * scale + offset (per dimension) before the Q network
  // sees them, and writes the mapped ones into the EnvSteps: e.g. a bounded box onto [-1, 1]
  // so that small-ranged features (MountainCar's velocity) weigh as much as large ones.
  void set_obs_transform(std::vector<float> scale, std::vector<float> offset);

  // Steps every env once: with probability epsilon a uniformly random action, else the greedy
  // one. Writes one EnvStep per env into `out` (resized to K; its buffers are reused).
  void step(float epsilon, std::vector<core::EnvStep>& out);

  long env_steps() const { return env_steps_; }
  long episodes() const { return episodes_; }
  const std::deque<double>& recent_returns() const { return recent_returns_; }

 private:
  envs::VectorEnv& env_;
  const core::nn::Mlp<float>& q_;
  bool dueling_;
  std::mt19937_64 rng_;
  long env_steps_ = 0, episodes_ = 0;
  std::deque<double> recent_returns_;
  core::nn::Mlp<float>::Cache cache_;
  Eigen::MatrixXf obs_, q_values_;
  std::vector<std::int32_t> actions_;
  Eigen::VectorXf scale_, offset_;  // empty: identity
};

}  // namespace ddsrl::actor
