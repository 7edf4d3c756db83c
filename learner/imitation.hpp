// The learner side of imitation learning (behaviour cloning, DAgger, DART): supervised
// learning of a policy from an aggregate of expert-labelled observations. The methods differ
// only in where the observations come from (experiment/imitate.hpp); the learner is the same:
//
//   box actions:      L = mean_b |mu(o_b) - a*_b|^2  (the policy's mean regressed on the label)
//   discrete actions: L = -mean_b log pi(a*_b | o_b)  (cross-entropy)
//
// on minibatches drawn by epochs of shuffled samples, Adam, optional global gradient-norm
// clipping. The policy is the ActorCritic of the policy-gradient methods (its value network
// untouched, its log std as initialized), so its evaluation policy (the mean, or the most
// likely action) is what `ddsrl eval` judges and what the imitation learner was fitted as;
// when it normalizes observations, its statistics are those of the aggregate, frozen while
// fitting. Not thread-safe.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "core/io/reader.hpp"
#include "core/io/writer.hpp"
#include "core/metrics.hpp"
#include "core/nn/optimizer.hpp"
#include "core/policy.hpp"
#include "learner/learner.hpp"

namespace ddsrl::core {
class ConfigNode;
}  // namespace ddsrl::core

namespace ddsrl::learner {

class Algorithm;

struct ImitationHyperparameters {
  float learning_rate = 1e-3f;   // Adam; the `imitation` library's BC uses Adam at 1e-3
  int batch_size = 64;           // the `imitation` library's BC uses 32
  int updates_per_round = 2000;  // gradient steps after each collection round
  float max_grad_norm = 0.0f;    // 0: no clipping
};

class ImitationLearner {
 public:
  // `policy` must outlive the learner. Throws std::invalid_argument on a batch size or update
  // count below 1, a negative learning rate or clip.
  ImitationLearner(core::ActorCritic& policy, ImitationHyperparameters hp, std::uint64_t seed);

  // Adds labelled observations: raw observations (obs_dim x B) and the expert's actions
  // (action_dim x B for a box; 1 x B holding action indices for a discrete space). Updates the
  // policy's observation statistics when it keeps them. Throws std::invalid_argument naming
  // what is wrong (sizes, a non-finite value, an index out of range), adding nothing.
  void add(const Eigen::Ref<const Eigen::MatrixXf>& obs, const Eigen::Ref<const Eigen::MatrixXf>& labels);
  long size() const { return size_; }

  // updates_per_round gradient steps on the aggregate (nothing when it is empty); sets
  // "train/loss" (mean over the steps), "train/final_loss" and "train/samples".
  void fit(core::Metrics& metrics);

  // Per action dimension, the mean squared difference between the policy's deterministic
  // action and the labels (box actions only; DART sizes its noise with it). Empty for no
  // samples.
  Eigen::VectorXd squared_error(const Eigen::Ref<const Eigen::MatrixXf>& obs,
                                const Eigen::Ref<const Eigen::MatrixXf>& labels);

  // The aggregate, the optimizer and the generator (the policy is the caller's to save): a
  // learner made the same way and loaded with it fits exactly as this one would. load_state()
  // throws core::io::FormatError for another policy's sizes, leaving the learner unchanged.
  void save_state(core::io::Writer& out) const;
  void load_state(core::io::Reader& in);

 private:
  core::ActorCritic& policy_;
  ImitationHyperparameters hp_;
  std::mt19937_64 rng_;
  core::nn::Adam optimizer_;
  int obs_dim_, label_dim_;
  bool discrete_;
  long size_ = 0;
  std::vector<float> obs_, labels_;  // column-major: obs_dim_ (label_dim_) floats per sample
  std::vector<long> order_;
  long cursor_ = 0;                  // position in the current epoch's order
};

// Imitation through the fleet (`algorithm: imitation`): the actors' "imitation" behaviour
// (actor/imitation_collector.hpp) runs the learner's broadcast policy or the expert and has the
// expert label every step; its chunks reach the learner through the replay's on-policy queue,
// one per actor per update. Each update adds the rollout's observations and labels (the
// chunk's actions) to the aggregate and takes updates_per_round Adam steps on it; the new
// weights go out as the next version, which the actors act with: one DAgger round per
// version. Its state is the ImitationLearner's, the aggregate included.
class ImitationRolloutLearner final : public RolloutLearner {
 public:
  ImitationRolloutLearner(core::ActorCritic& policy, ImitationHyperparameters hp, std::uint64_t seed);
  // Sets ImitationLearner::fit()'s metrics and "train/refused_labels" (a rollout the
  // aggregate refused: never one the replay validated).
  void learn(const core::Rollout& rollout, float progress_remaining, core::Metrics& metrics) override;
  void save_state(core::io::Writer& out) const override;
  void load_state(core::io::Reader& in) override;
  long size() const { return learner_.size(); }

 private:
  ImitationLearner learner_;
  bool discrete_;
  Eigen::MatrixXf labels_;
  long refused_ = 0;
};

// The registry entry (learner/registry.cpp): imitation read from its `imitation:` section.
std::unique_ptr<Algorithm> configure_imitation(core::ConfigNode& section);

}  // namespace ddsrl::learner
