// The actor-critic network pair that actors run and policy-gradient learners train: a policy
// MLP (logits for a discrete action space, the mean of a diagonal Gaussian for a box) and a
// separate value MLP. The Gaussian's log std is state-independent (one per action dimension),
// or with spec.sde the H x A matrix of gSDE (core/nn/distributions.hpp), H the width of the
// policy's last hidden layer, whose noise act() draws per environment and holds until
// reset_noise().
//
// Batches are column-major, one observation per column. Not thread-safe: act() and value()
// use internal caches. As a core::Model (kind "actor_critic", or "actor_critic_sde") its
// weights are the policy network's, then the value network's, then log_std; its evaluation
// policy is the mode of the action distribution on normalized observations.
#pragma once

#include <Eigen/Core>
#include <random>
#include <string>
#include <span>
#include <vector>

#include "core/model.hpp"
#include "core/nn/mlp.hpp"
#include "core/obs_normalizer.hpp"

namespace ddsrl::core {

struct PolicySpec {
  int obs_dim = 0;
  bool discrete = true;
  int action_dim = 0;  // choices (discrete) or box dimension
  std::vector<int> hidden = {64, 64};
  nn::Activation activation = nn::Activation::kTanh;
  float init_log_std = 0.0f;
  bool normalize_obs = false;  // keep running observation statistics (see ObsNormalizer)
  // gSDE (policy.sde): box actions only, at least one hidden layer. The noise is drawn anew
  // every sde_sample_freq steps of a rollout, and at each rollout's start (-1: only there);
  // Stable-Baselines3's use_sde and sde_sample_freq.
  bool sde = false;
  int sde_sample_freq = -1;
};

class ActorCritic final : public Model {
 public:
  static constexpr const char* kKind = "actor_critic";
  static constexpr const char* kSdeKind = "actor_critic_sde";

  using Matrix = Eigen::MatrixXf;
  using Vector = Eigen::VectorXf;

  // Orthogonal initialization as in Huang et al. (2022): sqrt(2) hidden gains, 0.01 for the
  // policy output, 1 for the value output. Throws std::invalid_argument on a bad spec.
  ActorCritic(PolicySpec spec, std::uint64_t seed);

  const PolicySpec& spec() const { return spec_; }
  nn::Mlp<float>& policy() { return pi_; }
  const nn::Mlp<float>& policy() const { return pi_; }
  nn::Mlp<float>& value_net() { return vf_; }
  // The Gaussian's log std: A values, or (sde) the H x A matrix column-major.
  Vector& log_std() { return log_std_; }
  const Vector& log_std() const { return log_std_; }
  // gSDE: H, the features' width (0 without sde); L as an H x A matrix; the features of the batch
  // last run through the policy network with `cache` (its last hidden layer, H x B).
  int sde_features() const { return spec_.sde ? spec_.hidden.back() : 0; }
  Eigen::Map<const Matrix> sde_log_std() const { return {log_std_.data(), sde_features(), spec_.action_dim}; }
  static const Matrix& sde_phi(const nn::Mlp<float>::Cache& cache) { return cache.a[cache.a.size() - 2]; }
  // Draws new exploration noise for `batch` environments (sde only; act() draws it itself when
  // the batch size changed).
  void reset_noise(Eigen::Index batch, std::mt19937_64& rng);

  // The observation statistics (disabled unless spec.normalize_obs). Actors update them with
  // raw observations and pass normalize()d ones to act(); so do evaluations, without updating.
  ObsNormalizer& normalizer() { return normalizer_; }
  const ObsNormalizer& normalizer() const { return normalizer_; }

  // For each column of obs (normalized, when the policy normalizes): an action (sampled, or the mode when deterministic), its log
  // probability and the value estimate. Discrete actions go to `discrete`, box actions to
  // `continuous` (action_dim x B, unclipped: the env clips).
  void act(const Eigen::Ref<const Matrix>& obs, std::mt19937_64& rng, bool deterministic,
           std::vector<int>& discrete, Matrix& continuous, Vector& log_prob, Vector& value);
  // Value estimates only.
  void value(const Eigen::Ref<const Matrix>& obs, Vector& out);

  // Exactly: bool discrete, the policy network, the value network, floats log_std (empty for
  // a discrete policy), the observation statistics. load() (kind kSdeKind: `sde`) throws
  // io::FormatError on malformed data or parts that do not fit together.
  void save(io::Writer& out) const override;
  static ActorCritic load(io::Reader& in, bool sde = false);

  // core::Model.
  ModelLayout layout() const override;
  std::unique_ptr<Model> clone() const override { return std::make_unique<ActorCritic>(*this); }
  std::size_t num_weights() const override;
  void get_weights(std::vector<float>& out) const override;
  void set_weights(std::span<const float> weights) override;
  ObsNormalizer* obs_normalizer() override { return normalizer_.enabled() ? &normalizer_ : nullptr; }
  void act_deterministic(const Eigen::Ref<const Eigen::MatrixXf>& raw_obs, std::vector<int>& discrete,
                         Eigen::MatrixXf& continuous) override;

 private:
  ActorCritic(PolicySpec spec, nn::Mlp<float> pi, nn::Mlp<float> vf, Vector log_std, ObsNormalizer normalizer);

  PolicySpec spec_;
  nn::Mlp<float> pi_, vf_;
  Vector log_std_;
  ObsNormalizer normalizer_;
  nn::Mlp<float>::Cache pi_cache_, vf_cache_;
  Matrix logp_, std_;
  Matrix noise_;  // gSDE: one H x A noise matrix per environment, a column each
};

}  // namespace ddsrl::core
