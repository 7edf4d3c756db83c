// Twin Delayed DDPG (Fujimoto et al., 2018, "Addressing Function Approximation Error in
// Actor-Critic Methods"): a deterministic actor (core::SquashedPolicy without noise, tanh head)
// and twin critics (learner/twin_critic.hpp), with the paper's three changes to DDPG:
//   - clipped double Q: y = r + discount min_i Q_target_i(s', u');
//   - target policy smoothing: u' = clip(mu_target(s') + clip(N(0, sigma), -c, c), -1, 1);
//   - delayed updates: the actor (loss -mean Q_1(s, mu(s))) and every target (Polyak tau) move
//     once every policy_delay critic steps.
// Critic loss sum_i mean (Q_i(s, u) - y)^2, as Stable-Baselines3's TD3, whose order and
// defaults this follows. Replay actions arrive on the environment's box and are mapped onto
// [-1, 1] here. Exploration is the actor's ("gaussian_noise": mu(s) plus Gaussian or
// Ornstein-Uhlenbeck noise, after a warm-up of uniform random actions).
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

// TD3's target and actor loss, templated on the scalar so that the tests check them in double.
// `actor` is a deterministic squashed policy's network (its head already through tanh).
template <class Scalar>
class Td3Losses {
 public:
  using Net = core::nn::Mlp<Scalar>;
  using Matrix = typename Net::Matrix;
  using Vector = typename Net::Vector;

  // y_b = reward_b + discount_b min_i Q_target_i(s'_b, u'_b) with the smoothed target action
  // u' = clip(target_actor(s') + clip(noise, -noise_clip, noise_clip), -1, 1); `noise` is the
  // Gaussian noise already scaled by its standard deviation (A x B). The smoothed actions stay
  // in smoothed() for inspection.
  void target(const Net& target_actor, TwinCritic<Scalar>& critics, const Eigen::Ref<const Matrix>& next_obs,
              const Matrix& noise, Scalar noise_clip, const Eigen::Ref<const Vector>& reward,
              const Eigen::Ref<const Vector>& discount, Vector& y);
  const Matrix& smoothed() const { return u_; }

  // -mean_b Q_1(s_b, actor(s_b)); adds its gradient w.r.t. the actor's parameters to `grad`.
  Scalar actor_loss(const Net& actor, TwinCritic<Scalar>& critics, const Eigen::Ref<const Matrix>& obs, Vector& grad);

 private:
  typename Net::Cache cache_;
  Matrix u_, du_;
  Vector q_, c_;
};

extern template class Td3Losses<float>;
extern template class Td3Losses<double>;

// Defaults: Stable-Baselines3's TD3 (policy_delay 2, target noise 0.2 clipped at 0.5, lr 1e-3,
// tau 0.005, batch 256); the rl-baselines3-zoo Pendulum-v1 entry adds gamma 0.98, 10k
// learning_starts, Gaussian exploration noise 0.1 and [400, 300] networks.
struct Td3Config {
  float gamma = 0.99f;               // per-step discount; the n-step discount comes with each item
  float tau = 0.005f;                // Polyak rate of every target
  float learning_rate = 1e-3f;       // Adam, actor and critics
  int batch_size = 256;
  int policy_delay = 2;              // critic steps per actor and target step
  float target_policy_noise = 0.2f;  // std of the smoothing noise, in [-1, 1] action units
  float target_noise_clip = 0.5f;
  float reward_scale = 1.0f;         // rewards are multiplied by it: keeps the critics' targets of a
                                     // size Adam's steps can fit
  std::vector<int> critic_hidden;    // empty: as the actor (policy.hidden)
  core::nn::Activation critic_activation = core::nn::Activation::kRelu;
  bool action_bias = true;           // false: no bias on the actor's output nor its hidden layers
                                     // (off_policy_section.hpp)
  float per_beta_start = 0.4f;       // importance-weight exponent (prioritized tables), annealed to 1
  float priority_epsilon = 1e-6f;    // added to |TD error| for new priorities
};

struct Td3Stats {
  float critic_loss = 0, actor_loss = 0, mean_q = 0;
  long updates = 0, actor_updates = 0;
};

class Td3 final : public TransitionLearner {
 public:
  // `policy` (deterministic) must outlive the learner, which owns a target copy of it; critics
  // and their targets are made here from `seed`, which also seeds the smoothing noise. Throws
  // std::invalid_argument for a stochastic policy.
  Td3(core::SquashedPolicy& policy, Td3Config config, std::uint64_t seed);

  // One critic step on `batch` (observations already through the policy's input map, actions
  // on the box), and on every policy_delay-th call an actor step and the target updates;
  // progress in [0, 1] anneals beta. New priorities (max_i |Q_i - y| + epsilon) go to
  // `priorities`.
  Td3Stats update(const core::TransitionBatch& batch, float progress, std::vector<double>& priorities);
  // TransitionLearner: update(), reported with Stable-Baselines3's metric names.
  void learn(const core::TransitionBatch& batch, float progress, std::vector<double>& priorities,
             core::Metrics& metrics) override;
  // TransitionLearner: see learner/learner.hpp, "State" (critics, targets, optimizers, generator,
  // counters; the policy is the driver's model).
  void save_state(core::io::Writer& out) const override;
  void load_state(core::io::Reader& in) override;

  const Td3Config& config() const { return config_; }
  TwinCritic<float>& critics() { return critics_; }
  const core::nn::Mlp<float>& target_actor() const { return target_actor_; }

 private:
  core::SquashedPolicy& policy_;
  Td3Config config_;
  std::mt19937_64 rng_;
  core::nn::Mlp<float> target_actor_;
  TwinCritic<float> critics_;
  Td3Losses<float> losses_;
  core::nn::Adam actor_adam_, critic_adam_[2];
  long updates_ = 0, actor_updates_ = 0;
  float last_actor_loss_ = 0;
  // Scratch.
  Eigen::MatrixXf unit_, noise_;
  Eigen::VectorXf reward_, y_, weight_, abs_td_, actor_grad_, critic_grad_[2];
};

// The registry entry (learner/registry.cpp): TD3 read from its `td3:` config section, which
// also holds its replay (table, rate limiter, n-step returns) and its exploration noise.
std::unique_ptr<Algorithm> configure_td3(core::ConfigNode& section);

}  // namespace ddsrl::learner
