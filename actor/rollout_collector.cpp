#include "actor/rollout_collector.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ddsrl::actor {

RolloutCollector::RolloutCollector(envs::VectorEnv& env, core::ActorCritic& policy, int steps,
                                   std::uint64_t seed)
    : env_(env), policy_(policy), steps_(steps), rng_(seed) {
  if (steps < 1) throw std::invalid_argument("a rollout needs at least one step");
  if (env.obs_dim() != policy.spec().obs_dim ||
      env.spec().action_space.is_discrete() != policy.spec().discrete) {
    throw std::invalid_argument("policy does not fit environment " + env.spec().id);
  }
  env_.reset(seed);
}

void RolloutCollector::scale_rewards(float gamma, float clip) {
  scale_rewards_ = true;
  reward_gamma_ = gamma;
  reward_clip_ = clip;
  return_stats_ = core::ObsNormalizer(1);
  discounted_return_ = Eigen::VectorXf::Zero(env_.size());
}

void RolloutCollector::on_new_parameters(const core::Moments& returns) {
  local_obs_ = core::Moments(policy_.normalizer().enabled() ? env_.obs_dim() : 0);
  local_returns_ = core::Moments(1);
  if (!scale_rewards_ || returns.dim() != 1 || returns.empty()) return;
  return_stats_.set_statistics(returns.mean, returns.var, returns.count);
}

void RolloutCollector::collect(core::Rollout& out) {
  const int k = env_.size(), d = env_.obs_dim();
  const bool discrete = policy_.spec().discrete;
  const int a_dim = policy_.spec().action_dim;
  out.steps = steps_;
  out.envs = k;
  const int n = steps_ * k;
  out.obs.resize(d, n);
  out.log_prob.resize(n);
  out.value.resize(n);
  out.reward.resize(n);
  out.final_value.setZero(n);
  out.terminated.assign(n, 0);
  out.truncated.assign(n, 0);
  if (discrete) {
    out.discrete_actions.resize(n);
  } else {
    out.continuous_actions.resize(a_dim, n);
  }

  using ConstMap = Eigen::Map<const Eigen::MatrixXf>;
  if (shared_) {
    obs_moments_ = core::Moments(policy_.normalizer().enabled() ? d : 0);
    return_moments_ = core::Moments(scale_rewards_ ? 1 : 0);
    if (local_obs_.dim() != obs_moments_.dim()) local_obs_ = core::Moments(obs_moments_.dim());
  }
  // What the policy sees: in one process its own running statistics; in a fleet the learner's
  // (broadcast with the weights) merged with what this actor saw since, as one process would
  // have them. Either way the rollout records what the policy acted on.
  const core::ObsNormalizer& normalizer = shared_ ? acting_ : policy_.normalizer();
  for (int t = 0; t < steps_; ++t) {
    const ConstMap raw(env_.obs().data(), d, k);
    if (shared_) {
      if (policy_.normalizer().enabled()) {
        obs_moments_.add(raw);
        local_obs_.add(raw);
      }
      acting_ = policy_.normalizer();
      acting_.merge(local_obs_);
    } else {
      policy_.normalizer().update(raw);
    }
    normalizer.normalize(raw, obs_);
    out.obs.middleCols(t * k, k) = obs_;
    // gSDE: new noise at the rollout's start and every sde_sample_freq steps (SB3's collect_rollouts).
    const int every = policy_.spec().sde_sample_freq;
    if (policy_.spec().sde && (t == 0 || (every > 0 && t % every == 0))) policy_.reset_noise(k, rng_);
    policy_.act(obs_, rng_, false, discrete_, continuous_, log_prob_, value_);
    out.log_prob.segment(t * k, k) = log_prob_;
    out.value.segment(t * k, k) = value_;
    if (discrete) {
      std::copy(discrete_.begin(), discrete_.end(), out.discrete_actions.begin() + t * k);
      env_.step(std::span<const std::int32_t>(discrete_.data(), discrete_.size()));
    } else {
      out.continuous_actions.middleCols(t * k, k) = continuous_;
      env_.step(std::span<const float>(continuous_.data(), static_cast<std::size_t>(continuous_.size())));
    }
    if (scale_rewards_) {
      for (int i = 0; i < k; ++i) discounted_return_[i] = reward_gamma_ * discounted_return_[i] + env_.rewards()[i];
      const Eigen::Map<const Eigen::MatrixXf> returns(discounted_return_.data(), 1, k);
      if (shared_) {
        return_moments_.add(returns);
        local_returns_.add(returns);
      } else {
        return_stats_.update(returns);
      }
    }
    double return_var = scale_rewards_ ? return_stats_.var()[0] : 1.0;
    if (shared_ && scale_rewards_) {
      core::ObsNormalizer merged = return_stats_;
      merged.merge(local_returns_);
      return_var = merged.var()[0];
    }
    const float reward_scale = scale_rewards_ ? static_cast<float>(1.0 / std::sqrt(return_var + 1e-8)) : 1.0f;
    int truncated = 0;
    for (int i = 0; i < k; ++i) {
      const int col = t * k + i;
      out.reward[col] = scale_rewards_ ? std::clamp(env_.rewards()[i] * reward_scale, -reward_clip_, reward_clip_)
                                       : env_.rewards()[i];
      if (scale_rewards_ && env_.done(i)) discounted_return_[i] = 0.0f;
      out.terminated[col] = env_.terminated()[i];
      out.truncated[col] = env_.truncated()[i] && !env_.terminated()[i];
      truncated += out.truncated[col];
      if (env_.done(i)) {
        ++episodes_;
        recent_returns_.push_back(env_.episode_return()[i]);
        if (recent_returns_.size() > 100) recent_returns_.pop_front();
      }
    }
    if (truncated > 0) {  // bootstrap values of the true final observations
      normalizer.normalize(ConstMap(env_.final_obs().data(), d, k), final_obs_);
      policy_.value(final_obs_, final_value_);
      for (int i = 0; i < k; ++i) {
        if (out.truncated[t * k + i]) out.final_value[t * k + i] = final_value_[i];
      }
    }
    env_steps_ += k;
  }
  normalizer.normalize(ConstMap(env_.obs().data(), d, k), obs_);
  policy_.value(obs_, out.last_value);
  out.last_obs = obs_;
}

void RolloutCollector::collect(core::ExperienceChunk& out) {
  collect(rollout_);
  core::to_chunk(rollout_, policy_.spec().discrete, out);
  if (shared_) {
    out.obs_moments = obs_moments_;
    out.return_moments = return_moments_;
  } else {
    out.obs_moments = core::Moments();
    out.return_moments = core::Moments();
  }
}

}  // namespace ddsrl::actor
