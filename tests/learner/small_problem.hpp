// The problem the learner tests train on: an environment's spaces with a small [16, 16] network
// and a budget of 10,000 env steps.
#pragma once

#include "envs/vector_env.hpp"
#include "learner/algorithm.hpp"

namespace ddsrl::testing_learner {

inline learner::Problem small_problem(const envs::VectorEnv& env) {
  const envs::EnvSpec& spec = env.spec();
  learner::Problem p;
  p.network.obs_dim = spec.observation_space.flat_size();
  p.network.discrete = spec.action_space.is_discrete();
  p.network.action_dim = p.network.discrete ? spec.action_space.n : spec.action_space.flat_size();
  p.network.hidden = {16, 16};
  p.obs_low.assign(spec.observation_space.low.begin(), spec.observation_space.low.end());
  p.obs_high.assign(spec.observation_space.high.begin(), spec.observation_space.high.end());
  if (!p.network.discrete) {
    p.action_low.assign(spec.action_space.low.begin(), spec.action_space.low.end());
    p.action_high.assign(spec.action_space.high.begin(), spec.action_space.high.end());
  }
  p.total_env_steps = 10000;
  return p;
}

}  // namespace ddsrl::testing_learner
