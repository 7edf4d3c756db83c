#include "learner/ppo.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/config.hpp"
#include "core/nn/distributions.hpp"
#include "learner/gae.hpp"
#include "learner/gradient_sync.hpp"
#include "learner/on_policy_algorithm.hpp"
#include "learner/vtrace.hpp"

namespace ddsrl::learner {

using Matrix = Eigen::MatrixXf;
using Vector = Eigen::VectorXf;
namespace nn = core::nn;

Ppo::Ppo(core::ActorCritic& policy, PpoConfig config, std::uint64_t seed)
    : policy_(policy),
      config_(config),
      rng_(seed),
      pi_opt_(policy.policy().num_params(), {config.learning_rate, 0.9f, 0.999f, config.adam_eps}),
      log_std_opt_(policy.log_std().size(), {config.learning_rate, 0.9f, 0.999f, config.adam_eps}),
      vf_opt_(policy.value_net().num_params(), {config.learning_rate, 0.9f, 0.999f, config.adam_eps}) {}

PpoStats Ppo::update(const core::Rollout& r, float progress_remaining) {
  const PpoConfig& c = config_;
  // Advantages and value targets: GAE over the behaviour's values, or, for rollouts of lagging
  // actors, V-trace over the learner's own values (advantages v_t - V(x_t): GAE itself when the
  // behaviour is the learner's policy). The clipped ratio is against the behaviour in both.
  if (c.vtrace) {
    vtrace_targets(policy_, r, {c.gamma, c.gae_lambda, c.vtrace_rho_bar, c.vtrace_c_bar}, current_log_prob_,
                   current_values_, returns_, advantages_);
    advantages_ = returns_ - current_values_;
  } else {
    compute_gae(r, c.gamma, c.gae_lambda, advantages_);
    returns_ = advantages_ + r.value;
  }
  const float lr = c.anneal_lr ? c.learning_rate * progress_remaining : c.learning_rate;
  const float clip = c.anneal_clip ? c.clip_range * progress_remaining : c.clip_range;
  const bool discrete = policy_.spec().discrete;
  const int n = r.size(), mb = std::min(c.minibatch_size, n);
  nn::Mlp<float>& pi = policy_.policy();
  nn::Mlp<float>& vf = policy_.value_net();

  std::vector<int> order(n), mb_actions(mb);
  std::iota(order.begin(), order.end(), 0);
  const bool sde = policy_.spec().sde;
  Matrix obs(r.obs.rows(), mb), cont_actions, logp, dlogits, dmean, dvalue(1, mb), sigma, dlog_sigma;
  Vector adv(mb), old_logp(mb), ret(mb), old_value(mb), w(mb), ent_w(mb), dlog_std;
  Vector pi_grad(pi.num_params()), vf_grad(vf.num_params()), ls_grad(policy_.log_std().size());
  nn::Mlp<float>::Cache pi_cache, vf_cache;

  PpoStats stats;
  stats.learning_rate = lr;
  stats.clip_range = clip;
  double kl_sum = 0, clip_sum = 0, pl_sum = 0, vl_sum = 0, ent_sum = 0, grad_norm_sum = 0;
  long batches = 0;
  for (int epoch = 0; epoch < c.epochs; ++epoch) {
    std::shuffle(order.begin(), order.end(), rng_);
    double epoch_kl = 0;
    int epoch_batches = 0;
    for (int start = 0; start + mb <= n; start += mb) {
      for (int j = 0; j < mb; ++j) {
        const int s = order[start + j];
        obs.col(j) = r.obs.col(s);
        adv[j] = advantages_[s];
        old_logp[j] = r.log_prob[s];
        ret[j] = returns_[s];
        old_value[j] = r.value[s];
        if (discrete) mb_actions[j] = r.discrete_actions[s];
      }
      if (!discrete) {
        cont_actions.resize(r.continuous_actions.rows(), mb);
        for (int j = 0; j < mb; ++j) cont_actions.col(j) = r.continuous_actions.col(order[start + j]);
      }
      if (c.normalize_advantage && sync_ != nullptr) {
        // Over the whole minibatch: every learner's part of it (as normalize_advantages).
        double moments[3] = {adv.cast<double>().sum(), adv.cast<double>().squaredNorm(), static_cast<double>(mb)};
        sync_->combine(GradientSync::Op::kSum, moments);
        const double mean = moments[0] / moments[2];
        const double var = std::max(0.0, moments[1] / moments[2] - mean * mean);
        if (moments[2] > 1) adv = (adv.array() - static_cast<float>(mean)) / (static_cast<float>(std::sqrt(var)) + 1e-8f);
      } else if (c.normalize_advantage && mb > 1) {
        normalize_advantages(adv);
      }

      // Policy: L = -mean(min(ratio A, clip(ratio) A)) - ent_coef mean(H).
      const Matrix& out = pi.forward(obs, pi_cache);
      Vector new_logp, entropy;
      if (discrete) {
        nn::log_softmax<float>(out, logp);
        new_logp = nn::categorical_log_prob<float>(logp, mb_actions);
        entropy = nn::categorical_entropy<float>(logp);
      } else if (sde) {  // the std of each state from its features (gSDE)
        nn::sde_std<float>(core::ActorCritic::sde_phi(pi_cache), policy_.sde_log_std(), sigma);
        new_logp = nn::gaussian_log_prob_std<float>(out, sigma, cont_actions);
        entropy = nn::gaussian_entropy_std<float>(sigma);
      } else {
        new_logp = nn::gaussian_log_prob<float>(out, policy_.log_std(), cont_actions);
        entropy = Vector::Constant(mb, nn::gaussian_entropy<float>(policy_.log_std()));
      }
      const Vector log_ratio = new_logp - old_logp;
      const Vector ratio = log_ratio.array().exp();
      double pl = 0, clipped = 0;
      for (int j = 0; j < mb; ++j) {
        const float unclipped_term = ratio[j] * adv[j];
        const float clipped_term = std::clamp(ratio[j], 1.0f - clip, 1.0f + clip) * adv[j];
        pl -= std::min(unclipped_term, clipped_term);
        // d/dlogp of -min(...): the unclipped branch carries the gradient ratio * A.
        w[j] = unclipped_term <= clipped_term ? -ratio[j] * adv[j] / mb : 0.0f;
        clipped += std::abs(ratio[j] - 1.0f) > clip;
      }
      ent_w.setConstant(-c.ent_coef / mb);
      pi_grad.setZero();
      ls_grad.setZero();
      if (discrete) {
        nn::categorical_grad<float>(logp, mb_actions, w, ent_w, dlogits);
        pi.backward(pi_cache, dlogits, pi_grad);
      } else if (sde) {
        nn::gaussian_grad_std<float>(out, sigma, cont_actions, w, dmean, dlog_sigma);
        dlog_sigma.array() -= c.ent_coef / mb;  // dH_b/dlog std_jb = 1
        Eigen::Map<Matrix> dL(ls_grad.data(), policy_.sde_features(), policy_.spec().action_dim);
        nn::sde_log_std_backward<float>(core::ActorCritic::sde_phi(pi_cache), policy_.sde_log_std(), sigma, dlog_sigma, dL);
        pi.backward(pi_cache, dmean, pi_grad);
      } else {
        nn::gaussian_grad<float>(out, policy_.log_std(), cont_actions, w, dmean, dlog_std);
        pi.backward(pi_cache, dmean, pi_grad);
        ls_grad = dlog_std.array() - c.ent_coef;  // dH/dlog_std = 1 for every state
      }

      // Value: vf_coef * 0.5 * mean((V - R)^2), optionally clipped around the old value.
      const Matrix& v = vf.forward(obs, vf_cache);
      double vl = 0;
      for (int j = 0; j < mb; ++j) {
        const float err = v(0, j) - ret[j];
        if (c.clip_value) {
          const float vc = old_value[j] + std::clamp(v(0, j) - old_value[j], -clip, clip);
          const float err_c = vc - ret[j];
          const bool use_clipped = err_c * err_c > err * err;
          vl += 0.5 * std::max(err * err, err_c * err_c);
          const bool inside = std::abs(v(0, j) - old_value[j]) < clip;
          dvalue(0, j) = use_clipped ? (inside ? c.vf_coef * err_c / mb : 0.0f) : c.vf_coef * err / mb;
        } else {
          vl += 0.5 * err * err;
          dvalue(0, j) = c.vf_coef * err / mb;
        }
      }
      vf_grad.setZero();
      vf.backward(vf_cache, dvalue, vf_grad);

      // Data-parallel: each part's gradient is its mean over mb; their mean is the minibatch's.
      if (sync_ != nullptr) {
        sync_->mean(pi_grad);
        sync_->mean(ls_grad);
        sync_->mean(vf_grad);
      }
      // One norm over all parameters, then the optimizer on each part.
      grad_norm_sum += nn::clip_grad_norm({&pi_grad, &ls_grad, &vf_grad}, c.max_grad_norm);
      pi_opt_.step(pi.params(), pi_grad, lr);
      vf_opt_.step(vf.params(), vf_grad, lr);
      if (!discrete) log_std_opt_.step(policy_.log_std(), ls_grad, lr);

      const double kl = ((ratio.array() - 1.0f) - log_ratio.array()).mean();
      kl_sum += kl;
      epoch_kl += kl;
      ++epoch_batches;
      clip_sum += clipped / mb;
      pl_sum += pl / mb;
      vl_sum += vl / mb;
      ent_sum += entropy.mean();
      ++batches;
    }
    stats.epochs_run = epoch + 1;
    double mean_kl = epoch_batches > 0 ? epoch_kl / epoch_batches : 0.0;
    if (sync_ != nullptr && c.target_kl > 0) {
      // Every learner stops at the same epoch, on the KL of the whole batch.
      double kl = mean_kl;
      sync_->combine(GradientSync::Op::kMean, std::span<double>(&kl, 1));
      mean_kl = kl;
    }
    if (c.target_kl > 0 && epoch_batches > 0 && mean_kl > c.target_kl) break;
  }
  if (batches > 0) {
    stats.policy_loss = static_cast<float>(pl_sum / batches);
    stats.value_loss = static_cast<float>(vl_sum / batches);
    stats.entropy = static_cast<float>(ent_sum / batches);
    stats.approx_kl = static_cast<float>(kl_sum / batches);
    stats.clip_fraction = static_cast<float>(clip_sum / batches);
    stats.grad_norm = static_cast<float>(grad_norm_sum / batches);
  }
  const float var_ret = (returns_.array() - returns_.mean()).square().mean();
  const Vector resid = returns_ - (c.vtrace ? current_values_ : r.value);
  const float var_resid = (resid.array() - resid.mean()).square().mean();
  stats.explained_variance = var_ret > 0 ? 1.0f - var_resid / var_ret : 0.0f;
  return stats;
}

void Ppo::learn(const core::Rollout& rollout, float progress_remaining, core::Metrics& metrics) {
  const PpoStats s = update(rollout, progress_remaining);
  core::set_metric(metrics, "train/policy_gradient_loss", s.policy_loss);
  core::set_metric(metrics, "train/value_loss", s.value_loss);
  core::set_metric(metrics, "train/entropy_loss", -s.entropy);
  core::set_metric(metrics, "train/approx_kl", s.approx_kl);
  core::set_metric(metrics, "train/clip_fraction", s.clip_fraction);
  core::set_metric(metrics, "train/explained_variance", s.explained_variance);
  core::set_metric(metrics, "train/learning_rate", s.learning_rate);
  core::set_metric(metrics, "train/clip_range", s.clip_range);
  core::set_metric(metrics, "train/n_epochs", s.epochs_run);
  core::set_metric(metrics, "train/grad_norm", s.grad_norm);
}

void Ppo::save_state(core::io::Writer& out) const {
  write_adam_state(out, "ppo", 1, rng_, {&pi_opt_, &log_std_opt_, &vf_opt_});
}

void Ppo::load_state(core::io::Reader& in) {
  read_adam_state(in, "ppo", 1, rng_, {&pi_opt_, &log_std_opt_, &vf_opt_});
}

// ---- The registry entry: the `ppo:` section. ----

namespace {

class PpoAlgorithm final : public OnPolicyAlgorithm {
 public:
  PpoAlgorithm(PpoConfig config, int n_steps) : OnPolicyAlgorithm(n_steps, config.gamma), config_(config) {}
  bool supports_sde() const override { return !config_.vtrace; }
  std::unique_ptr<RolloutLearner> make_rollout_learner(core::Model& model, const Problem&,
                                                       std::uint64_t seed) const override {
    return std::make_unique<Ppo>(actor_critic(model), config_, seed + 1);
  }

  std::shared_ptr<const Algorithm> data_parallel_part(int learners, std::string& why) const override {
    if (learners < 1 || config_.minibatch_size % learners != 0) {
      why = "ppo.minibatch_size " + std::to_string(config_.minibatch_size) + " is not a multiple of fleet.learners " +
            std::to_string(learners) + ": each learner's minibatch is an equal part of every minibatch";
      return nullptr;
    }
    PpoConfig part = config_;
    part.minibatch_size /= learners;
    return std::make_shared<PpoAlgorithm>(part, rollout_steps());
  }

 private:
  PpoConfig config_;
};

}  // namespace

std::unique_ptr<Algorithm> configure_ppo(core::ConfigNode& p) {
  PpoConfig o;
  const int n_steps = static_cast<int>(p.integer("n_steps", 32, 1, 1 << 20));
  o.gamma = static_cast<float>(p.number("gamma", o.gamma, 0, 1));
  o.gae_lambda = static_cast<float>(p.number("gae_lambda", o.gae_lambda, 0, 1));
  o.epochs = static_cast<int>(p.integer("epochs", o.epochs, 1, 10000));
  o.minibatch_size = static_cast<int>(p.integer("minibatch_size", o.minibatch_size, 1, 1 << 24));
  o.clip_range = static_cast<float>(p.number("clip_range", o.clip_range, 0, 10));
  o.anneal_clip = p.flag("anneal_clip", o.anneal_clip);
  o.clip_value = p.flag("clip_value", o.clip_value);
  o.ent_coef = static_cast<float>(p.number("ent_coef", o.ent_coef, 0, 10));
  o.vf_coef = static_cast<float>(p.number("vf_coef", o.vf_coef, 0, 100));
  o.max_grad_norm = static_cast<float>(p.number("max_grad_norm", o.max_grad_norm, 1e-9, 1e9));
  o.learning_rate = static_cast<float>(p.number("learning_rate", o.learning_rate, 1e-12, 10));
  o.anneal_lr = p.flag("anneal_lr", o.anneal_lr);
  o.normalize_advantage = p.flag("normalize_advantage", o.normalize_advantage);
  o.target_kl = static_cast<float>(p.number("target_kl", o.target_kl, -1, 100));
  o.adam_eps = static_cast<float>(p.number("adam_eps", o.adam_eps, 1e-12, 1));
  o.vtrace = p.flag("vtrace", o.vtrace);
  o.vtrace_rho_bar = static_cast<float>(p.number("vtrace_rho_bar", o.vtrace_rho_bar, 1e-6, 1e6));
  o.vtrace_c_bar = static_cast<float>(p.number("vtrace_c_bar", o.vtrace_c_bar, 1e-6, 1e6));
  return std::make_unique<PpoAlgorithm>(o, n_steps);
}

}  // namespace ddsrl::learner
