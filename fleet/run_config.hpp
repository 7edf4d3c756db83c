// The experiment config of `ddsrl train`: every key of the YAML file, read strictly (see
// core/config.hpp), with each algorithm's section.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/policy.hpp"
#include "learner/a2c.hpp"
#include "learner/dqn.hpp"
#include "learner/ppo.hpp"
#include "learner/trpo.hpp"

namespace ddsrl::fleet {

struct RunConfig {
  std::string env_id;
  std::vector<std::string> env_options;  // key=value
  std::string algorithm;
  std::uint64_t seed = 1;
  int envs = 8;
  long stop_env_steps = 100000;
  std::optional<double> stop_target_return;
  double stop_seconds = 0;
  int eval_episodes = 20;
  long eval_every = 0;
  core::PolicySpec policy;
  int n_steps = 32;  // rollout length per env, from the ppo or a2c section
  learner::PpoConfig ppo;
  learner::A2cConfig a2c;
  learner::TrpoConfig trpo;
  // DQN: the learner's settings and the replay and exploration around it.
  learner::DqnConfig dqn;
  int n_step = 1;
  long buffer_size = 100000;
  long learning_starts = 1000;
  std::string sampler = "uniform";
  double priority_exponent = 0.6;
  double samples_per_insert = 32;  // gradient samples per env step: batch * gradient_steps / train_freq
  double error_buffer = 0;         // 0: samples_per_insert + batch_size, the smallest safe buffer
  float epsilon_start = 1.0f, epsilon_end = 0.04f, epsilon_fraction = 0.16f;
  double output_gain = 1.0;  // orthogonal-init gain of the Q head
  bool scale_obs = false;    // map a bounded observation box onto [-1, 1]
  bool normalize_reward = false;  // on-policy: scale rewards by the return's running std
};

// Reads and validates `path` with `overrides` (dotted.key=value) applied first. Throws
// core::ConfigError naming the file, line and key of the first problem.
RunConfig read_config(const std::string& path, const std::vector<std::string>& overrides);

}  // namespace ddsrl::fleet
