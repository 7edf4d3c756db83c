// The experiment config of `ddsrl train`, `ddsrl launch` and the roles: every key of the YAML
// file, read strictly (core/config.hpp). The shared sections are read here; each algorithm
// reads its own section through the registry (learner/algorithm.hpp), so this file names no
// algorithm.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/policy.hpp"
#include "learner/algorithm.hpp"
#include "replay/table.hpp"

namespace ddsrl::experiment {

// How `ddsrl launch` and the roles split the run into processes (the `fleet:` section).
struct FleetConfig {
  int actors = 4;
  int envs_per_actor = 0;     // 0: envs / actors (at least 1), so the fleet steps as many envs as `ddsrl train`
  int publish_every = 1;      // updates between Parameters (default: the algorithm's)
  int max_policy_lag = 0;     // on-policy: chunks an actor may collect on one version beyond the first
  int chunk_steps = 16;       // off-policy: vector steps per experience chunk
  int inflight = 2;           // sample requests kept outstanding (default: the algorithm's)
  bool apex_epsilon = false;  // epsilon-greedy: one fixed epsilon per actor as in Ape-X (0.4^(1 + 7 i/(N-1)))
  int queue_capacity = 0;     // on-policy chunks the replay queue holds; 0: actors (one update's worth)
  double ready_seconds = 60;  // how long launch waits for every process to report ready
  // Chunks an actor keeps beyond the newest the replay took in (0: off); default 1 for
  // rollouts (a chunk is a whole rollout), 8 for transitions.
  int pacing_window = 8;
  double pacing_timeout = 1;  // seconds with nothing taken before an actor assumes its chunks lost
  double stall_seconds = 10;   // a process with no Status for this long is killed and restarted
  // Replay and learner snapshot this often (0: only on SIGTERM and Control). 5 s: a learner
  // killed loses at most 5 s of updates, for about 10 ms of writing (CartPole DQN, 1.1 MB).
  double snapshot_seconds = 5;
  // Replay processes (core/replay_shards.hpp): actor i feeds shard i mod replay_shards, each
  // shard holds buffer_size / replay_shards transitions, learners draw each batch from every
  // shard in proportion to its size. At most fleet.actors (a shard without an actor would hold
  // nothing).
  int replay_shards = 1;
  // Learner processes training one model data-parallel (learner/node/learner_group.hpp): each
  // draws 1/learners of every batch (dqn) or takes the rollouts of actors i with
  // i mod learners == its index and 1/learners of every minibatch (ppo); gradients are
  // averaged at every update, the lowest-index living learner publishes. dqn and ppo only; at
  // most 8; with replay shards, each learner draws its part of every batch from every shard.
  int learners = 1;
  // A learner group's bounds (learner/node/learner_group.hpp): a member silent this long
  // while the others wait in a round is dropped (peer), and one that sees the others but has
  // no part of its own for this long (its actors gone) leaves the round (round).
  double group_peer_seconds = 5;
  double group_round_seconds = 60;

  int actor_envs(int envs) const { return envs_per_actor > 0 ? envs_per_actor : std::max(1, envs / actors); }
};

struct RunConfig {
  std::string path;  // the config file
  std::string env_id;
  std::vector<std::string> env_options;  // key=value
  std::string algorithm_name;
  std::shared_ptr<const learner::Algorithm> algorithm;
  std::uint64_t seed = 1;
  int envs = 8;
  long stop_env_steps = 100000;
  std::optional<double> stop_target_return;
  double stop_seconds = 0;
  int eval_episodes = 20;
  long eval_every = 0;
  // The first evaluation comes at max(eval.every, eval.after) env steps, then every
  // eval.every: a run whose early part is not meant to end it (the fault tests) sets it.
  long eval_after = 0;
  core::PolicySpec policy;  // the network; its sizes come from the environment (problem())
  bool normalize_reward = false;  // on-policy: scale rewards by the return's running std
  FleetConfig fleet;
  std::string resolved_yaml;  // the config file with overrides applied
};

// Reads and validates `path` with `overrides` (dotted.key=value) applied first. Throws
// core::ConfigError naming the file, line and key of the first problem.
RunConfig read_config(const std::string& path, const std::vector<std::string>& overrides);

// The run as its algorithm sees it, read off one environment of the config. Throws
// core::ConfigError naming the config file when the algorithm cannot run the environment.
learner::Problem problem(const RunConfig& c);

// The algorithm's model for the run, initialized from `seed`. Throws core::ConfigError naming
// the config file when the config and the environment do not fit (e.g. dqn.scale_obs on an
// unbounded box).
std::unique_ptr<core::Model> make_model(const RunConfig& c, const learner::Problem& p, std::uint64_t seed);

// The replay table of a transitions algorithm. Its rate limiter's error buffer must admit
// `batches_in_flight` whole batches waiting at once (1 in one process; the learner's inflight
// requests in the fleet), or samples and inserts could block each other; a configured
// error_buffer below that is a core::ConfigError naming the config file.
replay::TableOptions table_options(const RunConfig& c, int batches_in_flight);

// The metadata of a policy file of this run after `env_steps` steps.
nlohmann::json policy_metadata(const RunConfig& c, long env_steps);

}  // namespace ddsrl::experiment
