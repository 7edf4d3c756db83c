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
#include "replay/table.hpp"

namespace ddsrl::fleet {

// How `ddsrl launch` and the roles split the run into processes (the `fleet:` section).
struct FleetConfig {
  int actors = 4;
  int envs_per_actor = 0;     // 0: envs / actors (at least 1), so the fleet steps as many envs as `ddsrl train`
  int publish_every = 0;      // updates between Parameters; 0: 1 on-policy, 10 for DQN
  int max_policy_lag = 0;     // on-policy: chunks an actor may collect on one version beyond the first
  int chunk_steps = 16;       // DQN: vector steps per experience chunk
  int inflight = 0;           // sample requests kept outstanding; 0: 2 on-policy, 4 for DQN
  bool apex_epsilon = false;  // DQN: one fixed epsilon per actor as in Ape-X (0.4^(1 + 7 i/(N-1)))
  int queue_capacity = 0;     // on-policy chunks the replay queue holds; 0: 4 x actors
  double ready_seconds = 60;  // how long launch waits for every process to report ready
};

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
  FleetConfig fleet;
  std::string resolved_yaml;  // the config file with overrides applied
};

// DQN's network for an observation of `obs_dim` floats and `num_actions` actions (one more
// output for a dueling head).
core::nn::MlpSpec q_network_spec(const RunConfig& c, int obs_dim, int num_actions);

// DQN's replay table. The rate limiter's error buffer must admit `batches_in_flight` whole
// batches waiting at once (1 in one process; the learner's inflight requests in the fleet), or
// samples and inserts could block each other; a configured dqn.error_buffer below that is a
// core::ConfigError naming `config_path`.
replay::TableOptions dqn_table_options(const RunConfig& c, const std::string& config_path, int batches_in_flight);

// Reads and validates `path` with `overrides` (dotted.key=value) applied first. Throws
// core::ConfigError naming the file, line and key of the first problem.
RunConfig read_config(const std::string& path, const std::vector<std::string>& overrides);

}  // namespace ddsrl::fleet
