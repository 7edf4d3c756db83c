#include "actor/actor_node.hpp"

#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>

#include "actor/q_actor.hpp"
#include "actor/rollout_collector.hpp"
#include "core/wire.hpp"
#include "envs/registry.hpp"

namespace ddsrl::actor {

using Clock = std::chrono::steady_clock;

struct ActorNode::Loop {
  ActorNodeOptions o;
  std::unique_ptr<envs::VectorEnv> venv;
  std::unique_ptr<core::ActorCritic> policy;
  std::unique_ptr<RolloutCollector> collector;
  std::unique_ptr<core::nn::Mlp<float>> q;
  std::unique_ptr<QActor> q_actor;
  core::dds::Signal signal;
  std::unique_ptr<core::dds::Participant> participant;
  std::unique_ptr<core::NodeLink> link;
  std::unique_ptr<core::dds::Writer<msg::Experience>> experience;
  std::unique_ptr<core::dds::Reader<msg::Parameters>> parameters;
  bool have_weights = false, stopping = false;
  std::uint64_t version = 0, chunk_number = 0, chunks_at_version = 0, refused = 0, reported_episodes = 0;
  std::string state = "starting";

  explicit Loop(ActorNodeOptions options) : o(std::move(options)) {
    venv = envs::make_vector_env(o.env_id, o.envs, envs::EnvOptions::parse(o.env_id, o.env_options));
    const std::uint64_t seed = o.seed * 1000003ULL + o.id.index * 7919ULL + o.id.incarnation * 104729ULL;
    if (o.on_policy) {
      policy = std::make_unique<core::ActorCritic>(o.policy, seed);
      collector = std::make_unique<RolloutCollector>(*venv, *policy, o.n_steps, seed);
      if (o.scale_rewards) collector->scale_rewards(o.reward_gamma);
    } else {
      q = std::make_unique<core::nn::Mlp<float>>(o.q_spec);
      q_actor = std::make_unique<QActor>(*venv, *q, o.dueling, seed);
      if (!o.obs_scale.empty()) q_actor->set_obs_transform(o.obs_scale, o.obs_offset);
    }
    participant = std::make_unique<core::dds::Participant>(o.dds);
    link = std::make_unique<core::NodeLink>(*participant, o.id, &signal);
    experience = participant->writer<msg::Experience>(core::dds::profile::kExperienceWriter);
    parameters = participant->reader<msg::Parameters>(core::dds::profile::kParametersReader, &signal);
  }

  long env_steps() const { return collector ? collector->env_steps() : q_actor->env_steps(); }
  long episodes() const { return collector ? collector->episodes() : q_actor->episodes(); }
  const std::deque<double>& recent() const { return collector ? collector->recent_returns() : q_actor->recent_returns(); }

  bool keep_going() { return !stopping && !core::stop_requested(); }

  void poll_control() {
    if (link->take_commands()) stopping = true;
  }

  // Takes every Parameters that arrived and applies the newest acceptable one.
  void take_parameters() {
    msg::Parameters p;
    while (parameters->take(p)) {
      if (p.run() != o.id.run || (have_weights && p.version() <= version)) continue;
      const std::string why = policy ? core::wire::unpack(p, *policy) : core::wire::unpack(p, *q, o.dueling);
      if (!why.empty()) {
        ++refused;
        std::cerr << "actor " << o.id.index << ": refused parameters version " << p.version() << ": " << why << '\n';
        continue;
      }
      if (!have_weights) {
        std::cerr << "actor " << o.id.index << ": parameters version " << p.version() << " after "
                  << link->seconds() << " s\n";
      }
      have_weights = true;
      version = p.version();
      chunks_at_version = 0;
    }
  }

  void heartbeat(bool force = false) {
    link->heartbeat(state, [&](msg::Status& s) {
      s.env_steps(static_cast<std::uint64_t>(env_steps()));
      s.episodes(static_cast<std::uint64_t>(episodes()));
      s.policy_version(version);
      // The returns of episodes finished since the last heartbeat (the deque keeps 100).
      const std::uint64_t fresh = std::min<std::uint64_t>(static_cast<std::uint64_t>(episodes()) - reported_episodes,
                                                          recent().size());
      s.returns(std::vector<double>(recent().end() - static_cast<long>(fresh), recent().end()));
      reported_episodes = static_cast<std::uint64_t>(episodes());
      s.counters(nlohmann::json{{"chunks", chunk_number}, {"refused_parameters", refused}}.dump());
    }, force);
  }

  // Waits (serving heartbeats and control) until weights newer than the actor's allow another
  // chunk. Returns false when stopping.
  bool wait_for_weights() {
    std::uint64_t seen = 0;
    while (keep_going()) {
      take_parameters();
      // Experience written before the replay's reader matched would reach nobody (volatile).
      if (have_weights && chunks_at_version <= static_cast<std::uint64_t>(o.max_policy_lag) &&
          experience->matched() > 0) {
        return true;
      }
      poll_control();
      heartbeat();
      signal.wait_until(seen, Clock::now() + std::chrono::milliseconds(50));
    }
    return false;
  }

  void publish(msg::Experience& chunk) {
    core::stamp(o.id, chunk);
    chunk.chunk_number(chunk_number++);
    chunk.policy_version(version);
    // Lossless profiles block while the replay is behind: retry, but keep obeying stop.
    while (keep_going() && !experience->write(chunk, Clock::now() + std::chrono::milliseconds(200))) {
      poll_control();
      heartbeat();
    }
    ++chunks_at_version;
  }

  float epsilon() const {
    if (o.apex) {
      const double frac = o.actors > 1 ? static_cast<double>(o.id.index) / (o.actors - 1) : 0.0;
      return static_cast<float>(std::pow(o.apex_epsilon, 1.0 + o.apex_alpha * frac));
    }
    const double fleet_steps = static_cast<double>(env_steps()) * o.actors;
    const double frac = std::min(1.0, fleet_steps / std::max(1.0, static_cast<double>(o.epsilon_steps)));
    return static_cast<float>(o.epsilon_start + frac * (o.epsilon_end - o.epsilon_start));
  }

  void run_on_policy() {
    core::Rollout rollout;
    msg::Experience chunk;
    while (wait_for_weights()) {
      state = "ready";
      collector->collect(rollout);
      core::wire::to_message(rollout, o.policy.discrete, chunk);
      publish(chunk);
      poll_control();
      heartbeat();
    }
  }

  void run_q() {
    std::vector<core::EnvStep> steps;
    msg::Experience chunk;
    const std::size_t obs_dim = static_cast<std::size_t>(o.q_spec.sizes.front());
    while (keep_going()) {
      // Off-policy data may come from any version: wait only for the first weights.
      if (!have_weights && !wait_for_weights()) break;
      state = "ready";
      take_parameters();
      chunk.obs_dim(static_cast<std::uint32_t>(obs_dim));
      chunk.action_dim(1);
      chunk.steps(0);
      chunk.envs(static_cast<std::uint32_t>(o.envs));
      chunk.env_index().clear();
      chunk.obs().clear();
      chunk.action().clear();
      chunk.reward().clear();
      chunk.next_obs().clear();
      chunk.terminated().clear();
      chunk.truncated().clear();
      for (int t = 0; t < o.chunk_steps; ++t) {
        q_actor->step(epsilon(), steps);
        for (const core::EnvStep& s : steps) {
          chunk.env_index().push_back(static_cast<std::uint32_t>(s.stream));
          chunk.obs().insert(chunk.obs().end(), s.obs.begin(), s.obs.end());
          chunk.action().push_back(s.action);
          chunk.reward().push_back(s.reward);
          chunk.next_obs().insert(chunk.next_obs().end(), s.next_obs.begin(), s.next_obs.end());
          chunk.terminated().push_back(s.terminated);
          chunk.truncated().push_back(s.truncated);
        }
      }
      publish(chunk);
      chunks_at_version = 0;  // off-policy: no lag limit
      poll_control();
      heartbeat();
    }
  }
};

ActorNode::ActorNode(ActorNodeOptions options) : loop_(std::make_unique<Loop>(std::move(options))) {}
ActorNode::~ActorNode() = default;

int ActorNode::run() {
  loop_->heartbeat(true);
  if (loop_->o.on_policy) {
    loop_->run_on_policy();
  } else {
    loop_->run_q();
  }
  loop_->state = "stopping";
  loop_->heartbeat(true);
  std::cerr << "actor " << loop_->o.id.index << ": stopped after " << loop_->chunk_number << " chunks, "
            << loop_->env_steps() << " env steps, policy version " << loop_->version << '\n';
  return 0;
}

}  // namespace ddsrl::actor
