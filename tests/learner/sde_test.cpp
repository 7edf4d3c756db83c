// gSDE (policy.sde) on real Pendulum rollouts: the collector's actions follow the density the
// learner trains, the noise is held for sde_sample_freq steps and no longer, and PPO trains
// the log std matrix. The formulas themselves are checked against finite differences in
// tests/core/nn_test.cpp.
#include <gtest/gtest.h>

#include <cmath>

#include "actor/rollout_collector.hpp"
#include "core/nn/distributions.hpp"
#include "envs/registry.hpp"
#include "learner/ppo.hpp"

using namespace ddsrl;
using Matrix = Eigen::MatrixXf;
using Vector = Eigen::VectorXf;

namespace {

core::PolicySpec pendulum_spec(std::vector<int> hidden, int sample_freq) {
  core::PolicySpec spec;
  spec.obs_dim = 3;
  spec.discrete = false;
  spec.action_dim = 1;
  spec.hidden = std::move(hidden);
  spec.sde = true;
  spec.sde_sample_freq = sample_freq;
  spec.init_log_std = -0.5f;
  return spec;
}

// The mean, the features and the std the policy gives each observation of `obs`.
void head(core::ActorCritic& policy, const Matrix& obs, Matrix& mean, Matrix& phi, Matrix& std) {
  core::nn::Mlp<float>::Cache cache;
  mean = policy.policy().forward(obs, cache);
  phi = core::ActorCritic::sde_phi(cache);
  core::nn::sde_std<float>(phi, policy.sde_log_std(), std);
}

}  // namespace

TEST(Sde, RolloutActionsFollowTheDensityTheLearnerTrains) {
  auto env = envs::make_vector_env("Pendulum-v1", 2);
  core::ActorCritic policy(pendulum_spec({16, 16}, 4), 1);
  ASSERT_EQ(policy.log_std().size(), 16);
  actor::RolloutCollector collector(*env, policy, 2048, 2);
  core::Rollout r;
  collector.collect(r);
  Matrix mean, phi, std;
  head(policy, r.obs, mean, phi, std);
  const Vector log_prob = core::nn::gaussian_log_prob_std<float>(mean, std, r.continuous_actions);
  EXPECT_LT((log_prob - r.log_prob).cwiseAbs().maxCoeff(), 1e-4f) << "the behaviour's log pi is the learner's";
  // Standardized, the noise is N(0, 1) (draws within a block of 4 steps are correlated, so the
  // bounds are loose for 4,096 samples but far tighter than a wrong std would need).
  const Vector z = ((r.continuous_actions - mean).array() / std.array()).row(0).transpose();
  const double m = z.mean(), var = (z.array() - m).square().mean();
  EXPECT_NEAR(m, 0.0, 0.15);
  EXPECT_NEAR(var, 1.0, 0.2);
}

TEST(Sde, NoiseIsHeldForSampleFreqSteps) {
  // One feature: the noise of env k at step t is e_k * phi_t, so noise / phi recovers e_k, the
  // same within each draw's steps and new at each draw.
  for (int freq : {1, 4, -1}) {
    auto env = envs::make_vector_env("Pendulum-v1", 2);
    core::ActorCritic policy(pendulum_spec({1}, freq), 3);
    const int steps = 64;
    actor::RolloutCollector collector(*env, policy, steps, 4);
    core::Rollout first, second;
    collector.collect(first);
    collector.collect(second);
    for (const core::Rollout* r : {&first, &second}) {
      Matrix mean, phi, std;
      head(policy, r->obs, mean, phi, std);
      const Vector e = ((r->continuous_actions - mean).array() / phi.array()).row(0).transpose();
      const int block = freq > 0 ? freq : steps;
      for (int k = 0; k < 2; ++k) {
        for (int t = 1; t < steps; ++t) {
          const float now = e[t * 2 + k], before = e[(t - 1) * 2 + k];
          if (t % block == 0) {
            EXPECT_GT(std::abs(now - before), 1e-4f) << "freq " << freq << ": a new draw at step " << t;
          } else {
            EXPECT_NEAR(now, before, 1e-3f * (1 + std::abs(now))) << "freq " << freq << ": held at step " << t;
          }
        }
      }
    }
    // Each rollout starts with a draw of its own.
    Matrix mean, phi, std;
    head(policy, first.obs, mean, phi, std);
    const float e_first = (first.continuous_actions(0, 0) - mean(0, 0)) / phi(0, 0);
    head(policy, second.obs, mean, phi, std);
    const float e_second = (second.continuous_actions(0, 0) - mean(0, 0)) / phi(0, 0);
    EXPECT_GT(std::abs(e_first - e_second), 1e-4f) << "freq " << freq;
  }
}

TEST(Sde, PpoTrainsTheLogStdMatrix) {
  auto env = envs::make_vector_env("Pendulum-v1", 2);
  core::ActorCritic policy(pendulum_spec({16, 16}, 4), 5);
  actor::RolloutCollector collector(*env, policy, 256, 6);
  learner::PpoConfig config;
  config.epochs = 4;
  config.minibatch_size = 64;
  config.learning_rate = 1e-3f;
  learner::Ppo ppo(policy, config, 7);
  const Vector before = policy.log_std();
  core::Rollout r;
  for (int i = 0; i < 4; ++i) {
    collector.collect(r);
    const learner::PpoStats s = ppo.update(r, 1.0f);
    EXPECT_TRUE(std::isfinite(s.policy_loss) && std::isfinite(s.entropy) && std::isfinite(s.approx_kl));
    EXPECT_LT(s.approx_kl, 0.1f) << "update " << i;
    EXPECT_LT(s.clip_fraction, 0.5f) << "update " << i;
  }
  EXPECT_TRUE(policy.log_std().allFinite());
  // Every entry of L moves: each feature's noise scale is trained, not one shared scale.
  EXPECT_GT((policy.log_std() - before).cwiseAbs().minCoeff(), 1e-5f);
}
// A run seeds its collector with the seed that initialized the network. The noise must not be
// drawn from that same sequence: with one hidden layer phi is nearly W obs, and noise equal to
// W's own Gaussian draws gave actions 15 to 20 std from the mean (PPO's ratios then overflowed).
TEST(Sde, NoiseIsIndependentOfTheNetworksInitialization) {
  for (int envs : {1, 4}) {
    auto env = envs::make_vector_env("Pendulum-v1", envs);
    core::PolicySpec spec = pendulum_spec({512}, 4);
    spec.init_log_std = 0.0f;
    core::ActorCritic policy(spec, 1);
    actor::RolloutCollector collector(*env, policy, 512, 1);  // the same seed, as `ddsrl train` does
    core::Rollout r;
    collector.collect(r);
    Matrix mean, phi, std;
    head(policy, r.obs, mean, phi, std);
    const Vector z = ((r.continuous_actions - mean).array() / std.array()).row(0).transpose();
    EXPECT_NEAR(z.squaredNorm() / static_cast<double>(z.size()), 1.0, 0.3) << envs << " envs";
    EXPECT_LT(z.cwiseAbs().maxCoeff(), 6.0f) << envs << " envs";
  }
}
