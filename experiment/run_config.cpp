#include "experiment/run_config.hpp"

#include <algorithm>

#include "core/chunk_validator.hpp"
#include "core/config.hpp"
#include "core/replay_shards.hpp"
#include "envs/registry.hpp"

namespace ddsrl::experiment {

RunConfig read_config(const std::string& path, const std::vector<std::string>& overrides) {
  core::ConfigNode root = core::ConfigNode::load_file(path);
  root.apply_overrides(overrides);
  RunConfig c;
  c.path = path;
  c.env_id = root.required_text("env");
  for (const auto& [k, v] : root.string_map("env_options")) c.env_options.push_back(k + "=" + v);
  c.algorithm_name = root.choice("algorithm", "ppo", learner::algorithm_names());
  const learner::AlgorithmEntry& entry = learner::find_algorithm(c.algorithm_name);
  const learner::AlgorithmDefaults& d = entry.defaults;
  c.seed = static_cast<std::uint64_t>(root.integer("seed", 1, 0, 1L << 62));
  c.envs = static_cast<int>(root.integer("envs", 8, 1, 4096));

  core::ConfigNode& stop = root.child("stop");
  c.stop_env_steps = stop.integer("env_steps", 100000, 1, 1L << 40);
  if (stop.has("target_return")) c.stop_target_return = stop.number("target_return", 0, -1e12, 1e12);
  c.stop_seconds = stop.number("seconds", 0, 0, 1e7);

  core::ConfigNode& eval = root.child("eval");
  c.eval_episodes = static_cast<int>(eval.integer("episodes", 20, 1, 100000));
  c.eval_every = eval.integer("every", c.stop_target_return ? 10000 : 0, 0, 1L << 40);
  c.eval_after = eval.integer("after", 0, 0, 1L << 40);

  core::ConfigNode& policy = root.child("policy");
  c.policy.hidden.clear();
  for (long h : policy.integers("hidden", d.hidden, 1, 1 << 16)) c.policy.hidden.push_back(static_cast<int>(h));
  c.policy.activation = core::nn::activation_from_string(policy.choice("activation", d.activation, {"tanh", "relu"}));
  c.policy.init_log_std = static_cast<float>(policy.number("init_log_std", 0.0, -20, 5));
  c.policy.normalize_obs = policy.flag("normalize_obs", false);
  c.policy.sde = policy.flag("sde", false);
  c.policy.sde_sample_freq = static_cast<int>(policy.integer("sde_sample_freq", -1, -1, 1 << 30));
  if (const std::vector<std::string> set = root.overridden();
      !c.policy.sde && std::find(set.begin(), set.end(), "policy.sde_sample_freq") != set.end()) {
    throw core::ConfigError(c.path + " (--set policy.sde_sample_freq): policy.sde is false, so policy.sde_sample_freq "
                            "is not used (set policy.sde=true)");
  }
  if (c.policy.sde_sample_freq == 0) {
    throw core::ConfigError(c.path + ": policy.sde_sample_freq is 0: steps between noise draws (>= 1), or -1 for "
                            "once a rollout");
  }
  c.normalize_reward = policy.flag("normalize_reward", false);

  // Every algorithm's section is read, so that each is checked whichever the run uses (a
  // config may carry several and switch with --set algorithm=...); the run keeps its own.
  for (const learner::AlgorithmEntry& e : learner::algorithms()) {
    std::unique_ptr<learner::Algorithm> a = e.configure(root.child(e.name));
    if (e.name == c.algorithm_name) c.algorithm = std::move(a);
  }
  if (c.policy.sde && !c.algorithm->supports_sde()) {
    throw core::ConfigError(c.path + ": policy.sde: gSDE exploration is built for ppo (without ppo.vtrace) only, not " +
                            c.algorithm_name + (c.algorithm_name == "ppo" ? " with ppo.vtrace" : ""));
  }
  // A section in the file may wait for another algorithm; one set on the command line is meant
  // for this run, and silently unused it would be a mistake nobody sees.
  const std::vector<std::string> names = learner::algorithm_names();
  for (const std::string& key : root.overridden()) {
    const std::string section = key.substr(0, key.find('.'));
    if (section == c.algorithm_name || std::find(names.begin(), names.end(), section) == names.end()) continue;
    throw core::ConfigError(c.path + " (--set " + key + "): this run's algorithm is " + c.algorithm_name + ", so the " +
                            section + " section is not used (set algorithm=" + section + " to run " + section + ")");
  }

  core::ConfigNode& f = root.child("fleet");
  FleetConfig& fc = c.fleet;
  fc.actors = static_cast<int>(f.integer("actors", fc.actors, 1, 256));
  fc.envs_per_actor = static_cast<int>(f.integer("envs_per_actor", 0, 0, 4096));
  fc.publish_every = static_cast<int>(f.integer("publish_every", d.publish_every, 1, 1 << 30));
  fc.max_policy_lag = static_cast<int>(f.integer("max_policy_lag", fc.max_policy_lag, 0, 1000));
  fc.chunk_steps = static_cast<int>(f.integer("chunk_steps", fc.chunk_steps, 1, 1 << 16));
  fc.inflight = static_cast<int>(f.integer("inflight", d.inflight, 1, 256));
  fc.apex_epsilon = f.flag("apex_epsilon", fc.apex_epsilon);
  fc.queue_capacity = static_cast<int>(f.integer("queue_capacity", 0, 0, 1 << 20));
  fc.ready_seconds = f.number("ready_seconds", fc.ready_seconds, 1, 3600);
  const bool rollouts = c.algorithm->experience() == core::ExperienceKind::kRollouts;
  fc.pacing_window = static_cast<int>(f.integer("pacing_window", rollouts ? 1 : 8, 0, 1 << 16));
  fc.pacing_timeout = f.number("pacing_timeout", fc.pacing_timeout, 0.01, 3600);
  fc.stall_seconds = f.number("stall_seconds", fc.stall_seconds, 1, 86400);
  fc.snapshot_seconds = f.number("snapshot_seconds", fc.snapshot_seconds, 0, 86400);
  fc.group_peer_seconds = f.number("group_peer_seconds", fc.group_peer_seconds, 0.5, 3600);
  fc.group_round_seconds = f.number("group_round_seconds", fc.group_round_seconds, 1, 86400);
  fc.replay_shards = static_cast<int>(f.integer("replay_shards", 1, 1, core::kMaxReplayShards));
  if (fc.replay_shards > fc.actors) {
    throw core::ConfigError(c.path + ": fleet.replay_shards is " + std::to_string(fc.replay_shards) + " but fleet.actors " +
                            std::to_string(fc.actors) + ": actor i feeds shard i mod replay_shards, so a shard beyond " +
                            "the actors would never hold anything");
  }
  if (!rollouts && fc.replay_shards > 1) {
    // Every batch draws from every shard that holds anything, each its part of the batch.
    const core::ReplaySpec r = c.algorithm->replay();
    const long share = core::shard_share(r.buffer_size, fc.replay_shards);
    if (r.batch_size < fc.replay_shards || r.batch_size > share) {
      throw core::ConfigError(c.path + ": " + c.algorithm_name + ".batch_size " + std::to_string(r.batch_size) +
                              " with fleet.replay_shards " + std::to_string(fc.replay_shards) +
                              ": a batch must have a transition for every shard and fit one shard's share of " +
                              c.algorithm_name + ".buffer_size (" + std::to_string(share) + ")");
    }
  }
  fc.learners = static_cast<int>(f.integer("learners", 1, 1, 8));
  if (fc.learners > 1) {
    std::string why;
    if (!c.algorithm->data_parallel_part(fc.learners, why)) {
      throw core::ConfigError(c.path + ": fleet.learners " + std::to_string(fc.learners) + " with algorithm " +
                              c.algorithm_name + ": " + why);
    }
    // Each member merges only its own actors' statistics: the group's models would differ.
    if (c.policy.normalize_obs || c.normalize_reward) {
      throw core::ConfigError(c.path + ": fleet.learners > 1 with policy.normalize_obs or policy.normalize_reward is not "
                              "supported yet: each learner would keep the statistics of its own actors only");
    }
    // Learner k trains on the rollouts of actors k, k + L, ...: every learner as many.
    if (rollouts && fc.actors % fc.learners != 0) {
      throw core::ConfigError(c.path + ": fleet.actors " + std::to_string(fc.actors) + " is not a multiple of fleet.learners " +
                              std::to_string(fc.learners) + ": each learner trains on the rollouts of an equal share of the actors");
    }
  }
  // An off-policy actor's chunk is chunk_steps vector steps of its envs: one longer than the
  // replay takes in (core::ChunkExpectation) would be built, sent and always refused.
  const long max_chunk = core::ChunkExpectation{}.max_steps;
  const long chunk = static_cast<long>(fc.chunk_steps) * fc.actor_envs(c.envs);
  if (!rollouts && chunk > max_chunk) {
    throw core::ConfigError(c.path + ": fleet.chunk_steps x envs per actor is " + std::to_string(chunk) +
                            " steps per chunk, more than the replay takes (" + std::to_string(max_chunk) + ")");
  }
  // An on-policy actor sends each rollout as one chunk: n_steps vector steps of its envs. The
  // rollout's length does not depend on the problem (only its reward scaling does), so an
  // empty one serves here, before the environment is made.
  if (rollouts) {
    const long rollout = static_cast<long>(c.algorithm->acting(learner::Problem{}).rollout_steps) * fc.actor_envs(c.envs);
    if (rollout > max_chunk) {
      const std::string envs_key = fc.envs_per_actor > 0 ? "fleet.envs_per_actor" : "envs / fleet.actors";
      throw core::ConfigError(c.path + ": " + c.algorithm_name + ".n_steps x envs per actor (" + envs_key + ") is " +
                              std::to_string(rollout) + " steps per rollout, more than the replay takes in one chunk (" +
                              std::to_string(max_chunk) + ")");
    }
  }
  root.expect_all_used();
  c.resolved_yaml = root.dump();
  return c;
}

learner::Problem problem(const RunConfig& c) {
  std::unique_ptr<envs::Env> env;
  try {
    env = envs::make_env(c.env_id, envs::EnvOptions::parse(c.env_id, c.env_options));
  } catch (const envs::EnvError& e) {
    // An unknown env id or a bad env option is the config's fault: name the file (fuzz_config).
    throw core::ConfigError(c.path + ": " + e.what());
  }
  const envs::EnvSpec& spec = env->spec();
  learner::Problem p;
  p.network = c.policy;
  p.network.obs_dim = spec.observation_space.flat_size();
  p.network.discrete = spec.action_space.is_discrete();
  p.network.action_dim = p.network.discrete ? spec.action_space.n : spec.action_space.flat_size();
  p.obs_low.assign(spec.observation_space.low.begin(), spec.observation_space.low.end());
  p.obs_high.assign(spec.observation_space.high.begin(), spec.observation_space.high.end());
  if (!p.network.discrete) {
    p.action_low.assign(spec.action_space.low.begin(), spec.action_space.low.end());
    p.action_high.assign(spec.action_space.high.begin(), spec.action_space.high.end());
  }
  p.normalize_reward = c.normalize_reward;
  p.total_env_steps = c.stop_env_steps;
  const std::string why = c.algorithm->unsuitable(p);
  if (!why.empty()) throw core::ConfigError(c.path + ": " + why + "; " + c.env_id + " has " + spec.action_space.describe());
  return p;
}

std::unique_ptr<core::Model> make_model(const RunConfig& c, const learner::Problem& p, std::uint64_t seed) {
  try {
    return c.algorithm->make_model(p, seed);
  } catch (const std::invalid_argument& e) {
    throw core::ConfigError(c.path + ": " + e.what() + " (" + c.env_id + ")");
  }
}

replay::TableOptions table_options(const RunConfig& c, int batches_in_flight) {
  const core::ReplaySpec r = c.algorithm->replay();
  replay::TableOptions t;
  t.name = "replay";
  t.capacity = static_cast<std::size_t>(r.buffer_size);
  t.sampler = r.sampler;
  t.priority_exponent = r.priority_exponent;
  t.seed = c.seed + 2;
  t.rate_limiter.min_size_to_sample = r.learning_starts;
  t.rate_limiter.samples_per_insert = r.samples_per_insert;
  // Whole batches must never deadlock against inserts: 2 * buffer >= spi + batches waiting.
  const double waiting = static_cast<double>(r.batch_size) * batches_in_flight;
  const double minimum_buffer = (r.samples_per_insert + waiting) / 2.0 + 1.0;
  t.rate_limiter.error_buffer = r.error_buffer > 0 ? r.error_buffer : r.samples_per_insert + waiting;
  if (t.rate_limiter.error_buffer < minimum_buffer) {
    throw core::ConfigError(c.path + ": " + c.algorithm_name + ".error_buffer must be at least (samples_per_insert + " +
                            "batch_size x " + std::to_string(batches_in_flight) + ") / 2 + 1 = " +
                            std::to_string(minimum_buffer) + " or whole batches could deadlock");
  }
  return t;
}

nlohmann::json policy_metadata(const RunConfig& c, long env_steps) {
  return {{"env", c.env_id}, {"env_options", c.env_options}, {"algorithm", c.algorithm_name}, {"env_steps", env_steps}};
}

}  // namespace ddsrl::experiment
