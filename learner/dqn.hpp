// Deep Q-learning (Mnih et al., 2015) with the common improvements: double DQN targets
// (van Hasselt et al., 2016), a target network updated by periodic copy or Polyak averaging,
// n-step returns (computed by the replay's NStepBuilder on insert), prioritized replay with
// importance weights and priority updates (Schaul et al., 2016), the Huber loss, and an
// optional dueling head (Wang et al., 2016). Exploration is the actor's (epsilon-greedy); the
// network is a core::QNetwork.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "core/nn/mlp.hpp"
#include "core/nn/optimizer.hpp"
#include "core/q_network.hpp"
#include "core/transition.hpp"
#include "learner/learner.hpp"

namespace ddsrl::core {
class ConfigNode;
}  // namespace ddsrl::core

namespace ddsrl::learner {

class Algorithm;

// Defaults after the rl-baselines3-zoo CartPole-v1 DQN settings (lr 2.3e-3, batch 64,
// [256, 256] ReLU, gamma 0.99).
struct DqnConfig {
  float gamma = 0.99f;             // per-step discount; the n-step discount comes with each item
  float learning_rate = 2.3e-3f;
  int batch_size = 64;
  bool double_q = true;            // online net picks the next action, target net values it
  bool dueling = false;            // Q = V + A - mean(A)
  float huber_delta = 1.0f;        // Huber loss threshold (SB3's smooth L1)
  int target_update_every = 128;   // gradient steps between target updates
  float tau = 1.0f;                // 1: copy; < 1: Polyak averaging at every update interval
  float max_grad_norm = 10.0f;
  float per_beta_start = 0.4f;     // importance-weight exponent, annealed to 1 over training
  // The sampler draws in proportion to priorities (importance weights differ). Uniform draws
  // weigh every transition 1: data-parallel learners need not combine the largest weight.
  bool prioritized = false;
  float priority_epsilon = 1e-6f;  // added to |TD error| for new priorities
  float adam_eps = 1e-8f;
};

struct DqnStats {
  float loss = 0, mean_q = 0, mean_abs_td = 0;
  float grad_norm = 0;  // before clipping
  long updates = 0;
};

class Dqn final : public TransitionLearner {
 public:
  // `q` is the online network (its head: A values, or 1 + A for dueling) and must outlive the
  // learner, which owns a target copy.
  Dqn(core::QNetwork& q, DqnConfig config);

  // One gradient step on `batch` (inputs already through q's input map, as actors store them);
  // progress in [0, 1] anneals beta. New priorities (|TD error| + epsilon), one per batch key,
  // go to `priorities`.
  DqnStats update(const core::TransitionBatch& batch, float progress, std::vector<double>& priorities);
  // TransitionLearner: update(), reported as Stable-Baselines3 names what it has.
  void learn(const core::TransitionBatch& batch, float progress, std::vector<double>& priorities,
             core::Metrics& metrics) override;
  // State "dqn" 1: i64 gradient steps (they time the target updates), the target network,
  // the Adam state.
  void save_state(core::io::Writer& out) const override;
  void load_state(core::io::Reader& in) override;
  // Data-parallel: the mean gradient before clipping, and PER's largest importance weight of
  // the whole batch.
  bool set_gradient_sync(GradientSync* sync) override {
    sync_ = sync;
    return true;
  }
  long updates() const { return updates_; }

  const DqnConfig& config() const { return config_; }
  const core::nn::Mlp<float>& target() const { return target_; }

 private:
  core::nn::Mlp<float>& q_;
  bool dueling_;
  core::nn::Mlp<float> target_;
  DqnConfig config_;
  core::nn::Adam adam_;
  long updates_ = 0;
  GradientSync* sync_ = nullptr;
  // Scratch.
  core::nn::Mlp<float>::Cache cache_, next_online_cache_, next_target_cache_;
  Eigen::MatrixXf q_now_, q_next_online_, q_next_target_, dq_, dhead_;
  Eigen::VectorXf grad_;
  std::vector<double> weight_;
};

// The registry entry (learner/registry.cpp): DQN read from its `dqn:` config section, which
// also holds its replay (table, rate limiter, n-step returns) and its exploration.
std::unique_ptr<Algorithm> configure_dqn(core::ConfigNode& section);

}  // namespace ddsrl::learner
