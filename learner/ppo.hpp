// Proximal Policy Optimization (Schulman et al., 2017) with the implementation details of
// Huang et al. (2022), "The 37 Implementation Details of PPO": GAE(lambda) advantages,
// per-minibatch advantage normalization, clipped surrogate, optional value clipping, entropy
// bonus, several epochs over shuffled minibatches, global gradient-norm clipping, Adam with
// eps 1e-5, linear learning-rate (and clip-range) annealing, and an optional target-KL stop.
// Truncated episodes bootstrap from the value of their final observation.
#pragma once

#include <cstdint>
#include <memory>
#include <random>

#include "core/nn/optimizer.hpp"
#include "core/policy.hpp"
#include "core/rollout.hpp"
#include "learner/learner.hpp"

namespace ddsrl::core {
class ConfigNode;
}  // namespace ddsrl::core

namespace ddsrl::learner {

class Algorithm;

// Defaults are the rl-baselines3-zoo CartPole-v1 PPO hyperparameters (n_envs 8, n_steps 32);
// the comment on each says what it controls.
struct PpoConfig {
  float gamma = 0.98f;          // discount
  float gae_lambda = 0.8f;      // GAE bias/variance trade-off
  int epochs = 20;              // passes over each rollout
  int minibatch_size = 256;     // samples per gradient step
  float clip_range = 0.2f;      // epsilon of the clipped surrogate
  bool anneal_clip = true;      // clip_range decays linearly to 0 with progress
  // Clip the value update to clip_range around the old value (CleanRL's clip_vloss). The bound
  // is in the return's units: CleanRL pairs it with reward normalization; on raw returns of
  // hundreds (Pendulum-v1) it all but stops the critic (a sweep: -781 against -167).
  bool clip_value = false;
  float ent_coef = 0.0f;        // entropy bonus weight
  float vf_coef = 0.5f;         // value-loss weight
  float max_grad_norm = 0.5f;   // global gradient-norm clip
  float learning_rate = 1e-3f;  // Adam step size at the start
  bool anneal_lr = true;        // learning rate decays linearly to 0 with progress
  bool normalize_advantage = true;
  float target_kl = -1.0f;      // stop the epochs early when approx KL exceeds it; <= 0: off
  float adam_eps = 1e-5f;
  // Off-policy correction for rollouts of lagging actors (fleet.max_policy_lag > 0): advantages
  // and value targets by V-trace over the learner's current values (learner/vtrace.hpp, with
  // gae_lambda as its trace decay); the clipped ratio stays against the behaviour.
  bool vtrace = false;
  float vtrace_rho_bar = 1.0f;  // IMPALA's defaults
  float vtrace_c_bar = 1.0f;
};

struct PpoStats {
  float policy_loss = 0, value_loss = 0, entropy = 0, approx_kl = 0, clip_fraction = 0;
  float explained_variance = 0;
  float grad_norm = 0;  // before clipping, mean over the minibatches
  float learning_rate = 0, clip_range = 0;  // as annealed for this update
  int epochs_run = 0;
};

class Ppo final : public RolloutLearner {
 public:
  // `policy` must outlive the learner; the learner updates its parameters in place.
  Ppo(core::ActorCritic& policy, PpoConfig config, std::uint64_t seed);

  // One PPO update on `rollout`; progress_remaining goes from 1 (start) to 0 (end of budget)
  // and scales the annealed learning rate and clip range.
  PpoStats update(const core::Rollout& rollout, float progress_remaining);
  // RolloutLearner: update(), reported with Stable-Baselines3's metric names.
  void learn(const core::Rollout& rollout, float progress_remaining, core::Metrics& metrics) override;
  // State "ppo" 1: the minibatch shuffling generator, the Adam states of the policy, log_std
  // and value parameters.
  void save_state(core::io::Writer& out) const override;
  void load_state(core::io::Reader& in) override;
  // Data-parallel: per minibatch the mean gradient before clipping and the advantages'
  // normalization over the whole minibatch; per epoch the KL early stop. The parts must be of
  // equal size, each learner's minibatches 1/L of the whole.
  bool set_gradient_sync(GradientSync* sync) override {
    sync_ = sync;
    return true;
  }

  const PpoConfig& config() const { return config_; }

 private:
  core::ActorCritic& policy_;
  PpoConfig config_;
  GradientSync* sync_ = nullptr;
  std::mt19937_64 rng_;
  core::nn::Adam pi_opt_, log_std_opt_, vf_opt_;
  Eigen::VectorXf advantages_, returns_, current_log_prob_, current_values_;
};

// The registry entry (learner/registry.cpp): PPO read from its `ppo:` config section.
std::unique_ptr<Algorithm> configure_ppo(core::ConfigNode& section);

}  // namespace ddsrl::learner
