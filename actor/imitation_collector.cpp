#include "actor/imitation_collector.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ddsrl::actor {

ImitationCollector::ImitationCollector(envs::VectorEnv& env, core::ActorCritic& policy, const core::ActingSpec& spec,
                                       const ExpertFactory& expert, std::uint64_t seed)
    : env_(env), policy_(policy), spec_(spec), rng_(seed) {
  if (spec.rollout_steps < 1) throw std::invalid_argument("imitation: a rollout needs at least one step");
  if (env.obs_dim() != policy.spec().obs_dim || env.spec().action_space.is_discrete() != policy.spec().discrete) {
    throw std::invalid_argument("imitation: policy does not fit environment " + env.spec().id);
  }
  const std::string& m = spec.imitation_method;
  if (m != "bc" && m != "dagger" && m != "dart") {
    throw std::invalid_argument("imitation: unknown method '" + m + "' (known: bc, dagger, dart)");
  }
  if (!(spec.imitation_beta >= 0 && spec.imitation_beta <= 1)) throw std::invalid_argument("imitation: beta outside [0, 1]");
  const bool discrete = env.spec().action_space.is_discrete();
  if (!(spec.imitation_noise >= 0) || !std::isfinite(spec.imitation_noise) || (discrete && spec.imitation_noise > 1)) {
    throw std::invalid_argument("imitation: noise below 0, not finite, or above 1 for a discrete space");
  }
  if (spec.imitation_episode_steps < 0) throw std::invalid_argument("imitation: episode_steps below 0");
  if (!expert) throw std::invalid_argument("imitation: no expert");
  for (int i = 0; i < env.size(); ++i) experts_.push_back(expert());
  env_.reset(seed);
}

core::Metrics ImitationCollector::metrics() const { return {{"imitation/expert_fraction", expert_fraction_}}; }

void ImitationCollector::collect(core::Rollout& out) {
  const int k = env_.size(), d = env_.obs_dim();
  const envs::Space& space = env_.spec().action_space;
  const bool discrete = space.is_discrete();
  const int a_dim = discrete ? 1 : space.flat_size();
  const int n = spec_.rollout_steps * k;
  out.steps = spec_.rollout_steps;
  out.envs = k;
  out.obs.resize(d, n);
  out.log_prob.setZero(n);
  out.value.setZero(n);
  out.reward.resize(n);
  out.final_value.setZero(n);
  out.terminated.assign(static_cast<std::size_t>(n), 0);
  out.truncated.assign(static_cast<std::size_t>(n), 0);
  out.last_value.setZero(k);
  if (discrete) {
    out.discrete_actions.resize(static_cast<std::size_t>(n));
  } else {
    out.continuous_actions.resize(a_dim, n);
  }
  const std::string& method = spec_.imitation_method;
  const double follow_expert = method == "dagger" && rounds_ > 0 ? std::pow(spec_.imitation_beta, static_cast<double>(rounds_)) : 1.0;
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::normal_distribution<double> normal;
  act_discrete_.resize(static_cast<std::size_t>(k));
  act_continuous_.resize(static_cast<std::size_t>(k) * static_cast<std::size_t>(discrete ? 0 : a_dim));
  long by_expert = 0;
  for (int t = 0; t < spec_.rollout_steps; ++t) {
    const Eigen::Map<const Eigen::MatrixXf> raw(env_.obs().data(), d, k);
    out.obs.middleCols(t * k, k) = raw;
    // The policy's deterministic action for every env (it normalizes raw observations itself),
    // drawn only when some step may need it.
    const bool learner_may_act = method == "dagger" && follow_expert < 1.0;
    if (learner_may_act) policy_.act_deterministic(raw, learner_discrete_, learner_continuous_);
    for (int i = 0; i < k; ++i) {
      const int col = t * k + i;
      const std::span<const float> obs(env_.obs().data() + static_cast<std::ptrdiff_t>(i) * d, static_cast<std::size_t>(d));
      std::int64_t label_index = 0;
      experts_[static_cast<std::size_t>(i)](env_.env(i), obs, label_index, label_);
      if (discrete) {
        if (label_index < 0 || label_index >= space.n) {
          throw std::runtime_error("imitation: the expert chose action " + std::to_string(label_index) + " of " +
                                   std::to_string(space.n));
        }
        out.discrete_actions[static_cast<std::size_t>(col)] = static_cast<int>(label_index);
      } else {
        if (label_.size() != static_cast<std::size_t>(a_dim)) {
          throw std::runtime_error("imitation: the expert gave " + std::to_string(label_.size()) + " action values, not " +
                                   std::to_string(a_dim));
        }
        for (int j = 0; j < a_dim; ++j) {
          if (!std::isfinite(label_[j])) throw std::runtime_error("imitation: the expert gave a non-finite action");
          out.continuous_actions(j, col) = std::clamp(label_[j], space.low[j], space.high[j]);
        }
      }
      // What is executed.
      const bool expert_acts = !(learner_may_act && uniform(rng_) >= follow_expert);
      by_expert += expert_acts;
      if (discrete) {
        std::int32_t a = expert_acts ? static_cast<std::int32_t>(label_index) : learner_discrete_[static_cast<std::size_t>(i)];
        if (method == "dart" && uniform(rng_) < spec_.imitation_noise) {
          a = static_cast<std::int32_t>(std::min<double>(uniform(rng_) * space.n, space.n - 1));
        }
        act_discrete_[static_cast<std::size_t>(i)] = a;
      } else {
        for (int j = 0; j < a_dim; ++j) {
          float u = expert_acts ? out.continuous_actions(j, col) : learner_continuous_(j, i);
          if (method == "dart") u = static_cast<float>(u + spec_.imitation_noise * normal(rng_));
          act_continuous_[static_cast<std::size_t>(i * a_dim + j)] = std::clamp(u, space.low[j], space.high[j]);
        }
      }
    }
    if (discrete) {
      env_.step(std::span<const std::int32_t>(act_discrete_.data(), act_discrete_.size()));
    } else {
      env_.step(std::span<const float>(act_continuous_.data(), act_continuous_.size()));
    }
    for (int i = 0; i < k; ++i) {
      const int col = t * k + i;
      out.reward[col] = env_.rewards()[i];
      out.terminated[static_cast<std::size_t>(col)] = env_.terminated()[i];
      out.truncated[static_cast<std::size_t>(col)] = env_.truncated()[i] && !env_.terminated()[i];
      if (env_.done(i)) {
        ++episodes_;
        recent_returns_.push_back(env_.episode_return()[i]);
        if (recent_returns_.size() > 100) recent_returns_.pop_front();
      } else if (spec_.imitation_episode_steps > 0 && env_.env(i).elapsed_steps() >= spec_.imitation_episode_steps) {
        // Cut short: a time limit of the collection, not of the task (no return reported).
        out.truncated[static_cast<std::size_t>(col)] = 1;
        env_.restart(i);
      }
    }
    env_steps_ += k;
  }
  out.last_obs = Eigen::Map<const Eigen::MatrixXf>(env_.obs().data(), d, k);
  expert_fraction_ = static_cast<double>(by_expert) / static_cast<double>(n);
  ++rounds_;
}

void ImitationCollector::collect(core::ExperienceChunk& out) {
  collect(rollout_);
  core::to_chunk(rollout_, policy_.spec().discrete, out);
  out.obs_moments = core::Moments();
  out.return_moments = core::Moments();
}

}  // namespace ddsrl::actor
