// Soft Actor-Critic (Haarnoja et al., 2018, "Soft Actor-Critic Algorithms and Applications"):
// maximum-entropy off-policy actor-critic for continuous actions. Twin critics with Polyak
// targets (learner/twin_critic.hpp), a tanh-squashed Gaussian actor (core::SquashedPolicy,
// log-probabilities corrected for the squash) trained through the reparameterization, and the
// entropy temperature alpha learned as log alpha towards a target entropy (-|A| by default).
// Each gradient step, as Stable-Baselines3's SAC orders it:
//   y      = r + discount (min_i Q_target_i(s', u') - alpha log pi(u' | s')),  u' ~ pi(. | s')
//   critic = 1/2 sum_i mean (Q_i(s, u) - y)^2
//   actor  = mean (alpha log pi(u~ | s) - min_i Q_i(s, u~)),  u~ ~ pi(. | s), after the critic step
//   alpha  = -log alpha mean(log pi(u~ | s) + target_entropy)
//   Q_target_i <- tau Q_i + (1 - tau) Q_target_i every target_update_every steps
// with alpha the value before its own step. Replay actions arrive on the environment's box and
// are mapped onto [-1, 1] here. Exploration is the actor's ("squashed_gaussian": samples, after
// a warm-up of uniform random actions).
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "core/nn/mlp.hpp"
#include "core/nn/optimizer.hpp"
#include "core/squashed_policy.hpp"
#include "core/transition.hpp"
#include "learner/learner.hpp"
#include "learner/twin_critic.hpp"

namespace ddsrl::core {
class ConfigNode;
}  // namespace ddsrl::core

namespace ddsrl::learner {

class Algorithm;

// SAC's three losses for given noise, templated on the scalar so that the tests check them in
// double against finite differences. `actor` is a stochastic squashed policy's network (a
// 2A-row head: mean, log std); `eps` standard normal noise (A x B). Scratch is kept between
// calls (no allocation for batches of one size).
template <class Scalar>
class SacLosses {
 public:
  using Net = core::nn::Mlp<Scalar>;
  using Matrix = typename Net::Matrix;
  using Vector = typename Net::Vector;

  // y_b = reward_b + discount_b (min_i Q_target_i(s'_b, u'_b) - alpha log pi(u'_b | s'_b)), u'
  // the squashed sample of the actor at next_obs with noise eps.
  void target(const Net& actor, TwinCritic<Scalar>& critics, const Eigen::Ref<const Matrix>& next_obs,
              const Matrix& eps, Scalar alpha, const Eigen::Ref<const Vector>& reward,
              const Eigen::Ref<const Vector>& discount, Vector& y);

  // mean_b (alpha log pi(u_b | s_b) - min_i Q_i(s_b, u_b)) for the squashed sample u of the
  // actor at obs with noise eps; adds its gradient w.r.t. the actor's parameters to `grad`
  // (the critics are not trained by it) and writes log pi(u_b | s_b) to `log_prob`.
  Scalar actor_loss(const Net& actor, TwinCritic<Scalar>& critics, const Eigen::Ref<const Matrix>& obs,
                    const Matrix& eps, Scalar alpha, Vector& grad, Vector& log_prob);

  // The temperature loss -log_alpha mean_b(log_prob_b + target_entropy) (log_prob held fixed);
  // `grad` gets its derivative w.r.t. log_alpha.
  static Scalar temperature_loss(Scalar log_alpha, const Vector& log_prob, Scalar target_entropy, Scalar& grad);

 private:
  typename Net::Cache cache_;
  Matrix pre_, u_, du_, dhead_;
  Vector log_prob_, q_, c_;
};

extern template class SacLosses<float>;
extern template class SacLosses<double>;

// Defaults: Stable-Baselines3's SAC (and the rl-baselines3-zoo Pendulum-v1 entry, which sets
// only learning_rate 1e-3 and 20k steps).
struct SacConfig {
  float gamma = 0.99f;              // per-step discount; the n-step discount comes with each item
  float tau = 0.005f;               // Polyak rate of the critics' targets
  float learning_rate = 3e-4f;      // Adam, for actor, critics and temperature alike
  int batch_size = 256;
  bool auto_entropy = true;         // learn alpha (ent_coef "auto"); false: alpha = ent_coef
  float ent_coef = 1.0f;            // the fixed alpha, or the learned one's start (SB3's "auto" starts at 1)
  float target_entropy = 0.0f;      // used when set_target_entropy; else -action_dim (SB3's "auto")
  bool set_target_entropy = false;
  int target_update_every = 1;      // gradient steps between target updates
  float reward_scale = 1.0f;        // rewards are multiplied by it (Haarnoja et al.'s reward scale): it
                                    // sets the returns' size against the entropy bonus and keeps
                                    // the critics' targets of a size Adam's steps can fit
  std::vector<int> critic_hidden;   // empty: as the actor (policy.hidden)
  core::nn::Activation critic_activation = core::nn::Activation::kRelu;
  bool action_bias = true;          // false: no bias on the actor's mean nor its hidden layers
                                    // (off_policy_section.hpp)
  float per_beta_start = 0.4f;      // importance-weight exponent (prioritized tables), annealed to 1
  float priority_epsilon = 1e-6f;   // added to |TD error| for new priorities
};

struct SacStats {
  float critic_loss = 0, actor_loss = 0, ent_coef = 0, ent_coef_loss = 0, mean_q = 0, mean_log_prob = 0;
  long updates = 0;
};

class Sac final : public TransitionLearner {
 public:
  // `policy` (stochastic) must outlive the learner; critics and their targets are made here
  // from `seed`, which also seeds the learner's noise. Throws std::invalid_argument for a
  // deterministic policy.
  Sac(core::SquashedPolicy& policy, SacConfig config, std::uint64_t seed);

  // One gradient step of critics, actor and temperature on `batch` (observations already
  // through the policy's input map, actions on the box); progress in [0, 1] anneals beta. New
  // priorities (max_i |Q_i - y| + epsilon), one per batch key, go to `priorities`.
  SacStats update(const core::TransitionBatch& batch, float progress, std::vector<double>& priorities);
  // TransitionLearner: update(), reported with Stable-Baselines3's metric names.
  void learn(const core::TransitionBatch& batch, float progress, std::vector<double>& priorities,
             core::Metrics& metrics) override;
  // TransitionLearner: see learner/learner.hpp, "State" (critics, targets, optimizers, generator,
  // counters; the policy is the driver's model).
  void save_state(core::io::Writer& out) const override;
  void load_state(core::io::Reader& in) override;

  const SacConfig& config() const { return config_; }
  TwinCritic<float>& critics() { return critics_; }
  float log_alpha() const { return log_alpha_; }
  float target_entropy() const { return target_entropy_; }

 private:
  core::SquashedPolicy& policy_;
  SacConfig config_;
  std::mt19937_64 rng_;
  TwinCritic<float> critics_;
  SacLosses<float> losses_;
  float log_alpha_, target_entropy_;
  core::nn::Adam actor_adam_, critic_adam_[2], alpha_adam_;
  long updates_ = 0;
  // Scratch.
  Eigen::MatrixXf unit_, eps_;
  Eigen::VectorXf reward_, y_, weight_, abs_td_, log_prob_, actor_grad_, critic_grad_[2], alpha_param_, alpha_grad_;
};

// The registry entry (learner/registry.cpp): SAC read from its `sac:` config section, which
// also holds its replay (table, rate limiter, n-step returns) and its warm-up.
std::unique_ptr<Algorithm> configure_sac(core::ConfigNode& section);

}  // namespace ddsrl::learner
