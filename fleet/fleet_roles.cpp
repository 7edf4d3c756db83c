#include "fleet/fleet_roles.hpp"

#include <unistd.h>

#include <chrono>
#include <iostream>

#include "core/config.hpp"
#include "envs/registry.hpp"
#include "fleet/policies.hpp"

namespace ddsrl::fleet {
namespace {

// The run's spaces, read off one environment of the config.
struct Spaces {
  int obs_dim = 0, action_dim = 0, num_actions = 0;
  bool discrete = true;
  envs::Space observation;
};

Spaces spaces_of(const RunConfig& c) {
  auto env = envs::make_env(c.env_id, envs::EnvOptions::parse(c.env_id, c.env_options));
  const envs::EnvSpec& spec = env->spec();
  Spaces s;
  s.obs_dim = spec.observation_space.flat_size();
  s.discrete = spec.action_space.is_discrete();
  s.num_actions = s.discrete ? spec.action_space.n : 0;
  s.action_dim = s.discrete ? 1 : spec.action_space.flat_size();
  s.observation = spec.observation_space;
  return s;
}

void check_fleet_can_run(const RunConfig& c, const Spaces& s, const std::string& path) {
  if (c.policy.normalize_obs) {
    throw core::ConfigError(path + ": policy.normalize_obs is not supported by the fleet yet: each actor would keep "
                                   "its own observation statistics; use `ddsrl train`");
  }
  if (c.algorithm == "dqn" && !s.discrete) {
    throw core::ConfigError(path + ": algorithm dqn needs a discrete action space; " + c.env_id + " has a box");
  }
}

core::dds::ParticipantOptions dds_options(const FleetArgs& a, const std::string& role) {
  return {a.qos, a.domain, a.run, role + "-" + std::to_string(a.index)};
}

core::NodeId node_id(const FleetArgs& a, const std::string& role) { return {a.run, role, a.index, a.incarnation}; }

core::PolicySpec policy_spec(const RunConfig& c, const Spaces& s) {
  core::PolicySpec p = c.policy;
  p.obs_dim = s.obs_dim;
  p.discrete = s.discrete;
  p.action_dim = s.discrete ? s.num_actions : s.action_dim;
  return p;
}

int envs_per_actor(const RunConfig& c) {
  return c.fleet.envs_per_actor > 0 ? c.fleet.envs_per_actor : std::max(1, c.envs / c.fleet.actors);
}

float on_policy_gamma(const RunConfig& c) {
  return c.algorithm == "a2c" ? c.a2c.gamma : c.algorithm == "trpo" ? c.trpo.gamma : c.ppo.gamma;
}

}  // namespace

std::string default_qos_file() { return std::string(DDSRL_SOURCE_DIR) + "/deploy/qos/default.xml"; }

replay::ReplayServiceOptions replay_options(const RunConfig& c, const FleetArgs& a, const std::string& path) {
  const Spaces s = spaces_of(c);
  check_fleet_can_run(c, s, path);
  replay::ReplayServiceOptions o;
  o.dds = dds_options(a, "replay");
  o.id = node_id(a, "replay");
  o.expect.run = a.run;
  o.expect.obs_dim = s.obs_dim;
  o.expect.action_dim = s.action_dim;
  o.expect.num_actions = s.num_actions;
  o.expect.on_policy = c.algorithm != "dqn";
  if (o.expect.on_policy) {
    o.queue = true;
    o.queue_capacity = static_cast<std::size_t>(c.fleet.queue_capacity > 0 ? c.fleet.queue_capacity : 4 * c.fleet.actors);
    return o;
  }
  // The learner keeps `inflight` whole batches waiting: the buffer must admit them all.
  o.tables.push_back(dqn_table_options(c, path, c.fleet.inflight + 1));
  o.n_step = c.n_step;
  o.gamma = c.dqn.gamma;
  return o;
}

learner::LearnerNodeOptions learner_options(const RunConfig& c, const FleetArgs& a, const std::string& path) {
  const Spaces s = spaces_of(c);
  check_fleet_can_run(c, s, path);
  learner::LearnerNodeOptions o;
  o.dds = dds_options(a, "learner");
  o.id = node_id(a, "learner");
  o.algorithm = c.algorithm;
  o.seed = c.seed;
  o.total_env_steps = c.stop_env_steps;
  o.publish_every = c.fleet.publish_every;
  o.inflight = c.fleet.inflight;
  o.policy = policy_spec(c, s);
  o.ppo = c.ppo;
  o.a2c = c.a2c;
  o.trpo = c.trpo;
  o.chunks_per_update = c.fleet.actors;
  o.max_policy_lag = c.fleet.max_policy_lag;
  o.q_spec = q_network_spec(c, s.obs_dim, s.num_actions);
  o.q_output_gain = c.output_gain;
  o.dqn = c.dqn;
  o.prioritized = c.sampler == "prioritized";
  o.samples_per_insert = c.samples_per_insert;
  nlohmann::json meta = policy_metadata(c, 0);
  if (c.algorithm == "dqn") {
    std::vector<float> scale, offset;
    obs_box_transform(c, s.observation, path, scale, offset);
    meta["obs_scale"] = scale;
    meta["obs_offset"] = offset;
  }
  o.checkpoint_metadata = meta.dump();
  return o;
}

actor::ActorNodeOptions actor_options(const RunConfig& c, const FleetArgs& a, const std::string& path) {
  const Spaces s = spaces_of(c);
  check_fleet_can_run(c, s, path);
  actor::ActorNodeOptions o;
  o.dds = dds_options(a, "actor");
  o.id = node_id(a, "actor");
  o.env_id = c.env_id;
  o.env_options = c.env_options;
  o.envs = envs_per_actor(c);
  o.seed = c.seed;
  o.actors = c.fleet.actors;
  o.on_policy = c.algorithm != "dqn";
  o.policy = policy_spec(c, s);
  o.n_steps = c.n_steps;
  o.max_policy_lag = c.fleet.max_policy_lag;
  o.scale_rewards = c.normalize_reward;
  o.reward_gamma = on_policy_gamma(c);
  o.q_spec = q_network_spec(c, s.obs_dim, s.num_actions);
  o.dueling = c.dqn.dueling;
  if (!o.on_policy) obs_box_transform(c, s.observation, path, o.obs_scale, o.obs_offset);
  o.chunk_steps = c.fleet.chunk_steps;
  o.epsilon_start = c.epsilon_start;
  o.epsilon_end = c.epsilon_end;
  o.epsilon_steps = std::max(1L, static_cast<long>(static_cast<double>(c.epsilon_fraction) * c.stop_env_steps));
  o.apex = c.fleet.apex_epsilon;
  return o;
}

namespace {

struct RoleArgs {
  std::string config;
  std::vector<std::string> overrides;
  FleetArgs fleet;
};

void add_common(CLI::App* cmd, RoleArgs& r) {
  cmd->add_option("config", r.config, "experiment config (YAML)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--set", r.overrides, "override a config key: dotted.key=value")->take_all();
  cmd->add_option("--qos", r.fleet.qos, "Fast DDS profile file")->default_val(default_qos_file());
  cmd->add_option("--run", r.fleet.run, "run name: the DDS partition every process of the run uses")
      ->default_val("ddsrl");
  cmd->add_option("--domain", r.fleet.domain, "DDS domain id")->default_val(0)->check(CLI::Range(0, 232));
  cmd->add_option("--index", r.fleet.index, "index within the role")->default_val(0);
  // By hand, a restart must look like a new incarnation: default to something that changes.
  cmd->add_option("--incarnation", r.fleet.incarnation, "changes at every restart (the launcher counts)")
      ->default_val(static_cast<std::uint32_t>(getpid()));
}

template <class Options, class Node>
int run_role(const RoleArgs& r, Options (*make)(const RunConfig&, const FleetArgs&, const std::string&)) {
  const RunConfig c = read_config(r.config, r.overrides);
  Options options = make(c, r.fleet, r.config);
  core::install_stop_handlers();
  Node node(std::move(options));
  return node.run();
}

}  // namespace

void add_role_commands(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<RoleArgs>();
  CLI::App* replay = app.add_subcommand("replay", "serve the run's replay tables over DDS");
  add_common(replay, *args);
  replay->callback([args, &exit_code] {
    exit_code = run_role<replay::ReplayServiceOptions, replay::ReplayService>(*args, replay_options);
  });
  CLI::App* learner = app.add_subcommand("learner", "train from the replay service and publish parameters");
  add_common(learner, *args);
  learner->callback([args, &exit_code] {
    exit_code = run_role<learner::LearnerNodeOptions, learner::LearnerNode>(*args, learner_options);
  });
  CLI::App* actor = app.add_subcommand("actor", "step environments and publish experience");
  add_common(actor, *args);
  actor->callback([args, &exit_code] {
    exit_code = run_role<actor::ActorNodeOptions, actor::ActorNode>(*args, actor_options);
  });
}

}  // namespace ddsrl::fleet
