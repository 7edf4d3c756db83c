// Deep Q-learning (Mnih et al., 2015) with the common improvements: double DQN targets
// (van Hasselt et al., 2016), a target network updated by periodic copy or Polyak averaging,
// n-step returns (computed by the replay's NStepBuilder on insert), prioritized replay with
// importance weights and priority updates (Schaul et al., 2016), the Huber loss, and an
// optional dueling head (Wang et al., 2016). Exploration is the actor's (epsilon-greedy).
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "core/nn/mlp.hpp"
#include "core/nn/optimizer.hpp"
#include "core/transition.hpp"

namespace ddsrl::learner {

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
  float priority_epsilon = 1e-6f;  // added to |TD error| for new priorities
  float adam_eps = 1e-8f;
};

struct DqnStats {
  float loss = 0, mean_q = 0, mean_abs_td = 0;
  long updates = 0;
};

class Dqn {
 public:
  // `q` is the online network (its output is the Q head: A values, or 1 + A for dueling); the
  // learner owns a target copy. `q` must outlive the learner.
  Dqn(core::nn::Mlp<float>& q, DqnConfig config);

  // One gradient step on `batch`; progress in [0, 1] anneals beta. New priorities (|TD error|
  // + epsilon) for the batch's keys are written to keys/priorities for the table.
  DqnStats update(const std::vector<core::SampledItem>& batch, float progress, std::vector<core::Key>& keys,
                  std::vector<double>& priorities);

  // The initialization every Q network of a run gets (train, fleet learner): orthogonal with
  // gain sqrt(2) on hidden layers and `output_gain` on the head, from `seed`.
  static void init_network(core::nn::Mlp<float>& q, double output_gain, std::uint64_t seed);

  // Q values for a batch of observations (obs_dim x B) from a network with this learner's
  // head layout (plain or dueling).
  static void q_values(const core::nn::Mlp<float>& net, bool dueling, const Eigen::MatrixXf& obs,
                       core::nn::Mlp<float>::Cache& cache, Eigen::MatrixXf& q);

  const DqnConfig& config() const { return config_; }
  const core::nn::Mlp<float>& target() const { return target_; }

 private:
  core::nn::Mlp<float>& q_;
  core::nn::Mlp<float> target_;
  DqnConfig config_;
  core::nn::Adam adam_;
  long updates_ = 0;
  // Scratch.
  core::nn::Mlp<float>::Cache cache_, next_online_cache_, next_target_cache_;
  Eigen::MatrixXf obs_, next_obs_, q_now_, q_next_online_, q_next_target_, dq_, dhead_;
  Eigen::VectorXf grad_;
};

}  // namespace ddsrl::learner
