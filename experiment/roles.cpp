#include "experiment/roles.hpp"

#include <filesystem>

#include "core/config.hpp"
#include "core/data_files.hpp"
#include "core/replay_shards.hpp"
#include "experiment/expert.hpp"

namespace ddsrl::experiment {
namespace {

core::dds::ParticipantOptions dds_options(const FleetArgs& a, const std::string& role) {
  core::dds::ParticipantOptions o{.qos_file = a.qos, .domain = a.domain, .run = a.run, .name = role + "-" + std::to_string(a.index)};
  o.security = a.security;
  o.identity = role;
  o.shared_memory = a.shared_memory;
  return o;
}

core::dds::NodeId node_id(const FleetArgs& a, const std::string& role) { return {a.run, role, a.index, a.incarnation}; }

// The folder a role's checkpoints and snapshots live under: the run folder the launcher gave it
// (its snapshots folder's parent), or where it was started by hand.
std::string run_folder(const FleetArgs& a) {
  return a.snapshot_dir.empty() ? "." : std::filesystem::path(a.snapshot_dir).parent_path().string();
}

}  // namespace

std::string default_qos_file() { return core::data_file("qos/default.xml"); }

replay::ReplayServiceOptions replay_options(const RunConfig& c, const FleetArgs& a) {
  const learner::Problem p = problem(c);
  replay::ReplayServiceOptions o;
  o.dds = dds_options(a, "replay");
  o.id = node_id(a, "replay");
  o.run_folder = run_folder(a);
  o.snapshot_dir = a.snapshot_dir;
  o.snapshot_seconds = c.fleet.snapshot_seconds;
  o.shards = c.fleet.replay_shards;
  o.learners = c.fleet.learners;
  o.expect.run = a.run;
  o.expect.obs_dim = p.network.obs_dim;
  o.expect.action_dim = p.network.discrete ? 1 : p.network.action_dim;
  o.expect.num_actions = p.network.discrete ? p.network.action_dim : 0;
  o.expect.on_policy = c.algorithm->experience() == core::ExperienceKind::kRollouts;
  if (o.expect.on_policy) {
    o.queue = true;
    // One update's worth by default: a deeper queue holds chunks of ever older versions while
    // actors that may run ahead (fleet.max_policy_lag) keep it full.
    o.queue_capacity = static_cast<std::size_t>(c.fleet.queue_capacity > 0 ? c.fleet.queue_capacity : c.fleet.actors);
    return o;
  }
  // Off-policy continuous actors clip to the box (actor/continuous_explorer): hold them to it.
  if (!p.network.discrete) {
    o.expect.action_low = p.action_low;
    o.expect.action_high = p.action_high;
  }
  // The learner keeps `inflight` whole batches waiting: the buffer must admit them all (a
  // shard's part of a batch is at most the batch).
  o.tables.push_back(table_options(c, c.fleet.inflight + 1));
  // A shard holds its share of the buffer and starts sampling at its share of the warm-up, so
  // R shards hold what one replay would and the learner starts when one replay would.
  replay::TableOptions& t = o.tables.back();
  t.capacity = static_cast<std::size_t>(core::shard_share(static_cast<std::int64_t>(t.capacity), o.shards));
  t.rate_limiter.min_size_to_sample = core::shard_share(t.rate_limiter.min_size_to_sample, o.shards);
  t.seed += a.index;  // each shard samples its own stream
  const core::ReplaySpec r = c.algorithm->replay();
  o.n_step = r.n_step;
  o.gamma = r.gamma;
  return o;
}

learner::LearnerNodeOptions learner_options(const RunConfig& c, const FleetArgs& a) {
  learner::LearnerNodeOptions o;
  o.problem = problem(c);
  make_model(c, o.problem, c.seed);  // a config the model refuses fails here, naming the file
  o.dds = dds_options(a, "learner");
  o.id = node_id(a, "learner");
  o.algorithm = c.algorithm;
  o.learners = c.fleet.learners;
  o.group_peer_timeout = std::chrono::milliseconds(static_cast<long>(c.fleet.group_peer_seconds * 1000));
  o.group_absent_timeout = std::chrono::milliseconds(static_cast<long>(c.fleet.group_round_seconds * 1000));
  if (o.learners > 1) {
    // Each of L learners trains on its part of every batch (checked when the config loaded).
    std::string why;
    o.algorithm = c.algorithm->data_parallel_part(o.learners, why);
    if (!o.algorithm) throw core::ConfigError(c.path + ": fleet.learners: " + why);
  }
  o.seed = c.seed;
  o.publish_every = c.fleet.publish_every;
  o.inflight = c.fleet.inflight;
  o.replay_shards = c.fleet.replay_shards;
  if (c.algorithm->experience() == core::ExperienceKind::kTransitions) {
    o.shard_capacity = core::shard_share(c.algorithm->replay().buffer_size, c.fleet.replay_shards);  // as replay_options
  }
  o.chunks_per_update = c.fleet.actors / c.fleet.learners;  // learner k: the rollouts of actors k, k + L, ...
  o.max_policy_lag = c.fleet.max_policy_lag;
  o.checkpoint_metadata = policy_metadata(c, 0);
  o.run_folder = run_folder(a);
  o.snapshot_dir = a.snapshot_dir;
  o.snapshot_seconds = c.fleet.snapshot_seconds;
  o.min_version = a.min_version;
  o.min_epoch = a.min_epoch;
  return o;
}

actor::ActorNodeOptions actor_options(const RunConfig& c, const FleetArgs& a) {
  const learner::Problem p = problem(c);
  actor::ActorNodeOptions o;
  o.dds = dds_options(a, "actor");
  o.id = node_id(a, "actor");
  o.env_id = c.env_id;
  o.env_options = c.env_options;
  o.envs = c.fleet.actor_envs(c.envs);
  o.seed = c.seed;
  o.model = make_model(c, p, c.seed);  // its weights come from the learner
  o.experience = c.algorithm->experience();
  o.acting = c.algorithm->acting(p);
  o.acting.apex = c.fleet.apex_epsilon;
  // Imitation: the expert labels on the actor's side; the actor layer knows no controller.
  if (o.acting.behaviour == "imitation") {
    o.expert = expert_factory(expert_spec(c.path, c.env_id, c.env_options, o.acting));
  }
  // The learner keeps the run's observation statistics and reward scale (learner/node).
  o.place = {a.index, c.fleet.actors, c.fleet.chunk_steps, /*learner_keeps_statistics=*/true};
  o.max_policy_lag = c.fleet.max_policy_lag;
  o.pacing_window = c.fleet.pacing_window;
  o.pacing_timeout = c.fleet.pacing_timeout;
  o.recollect_after = c.fleet.learners > 1 ? 10.0 : 0.0;  // as the learner's "no update for 10 s"
  o.replay_shards = c.fleet.replay_shards;
  return o;
}

int run_replay(const RunConfig& c, const FleetArgs& a) {
  replay::ReplayService node(replay_options(c, a));
  return node.run();
}

int run_learner(const RunConfig& c, const FleetArgs& a) {
  learner::LearnerNode node(learner_options(c, a));
  return node.run();
}

int run_actor(const RunConfig& c, const FleetArgs& a) {
  actor::ActorNode node(actor_options(c, a));
  return node.run();
}

}  // namespace ddsrl::experiment
