// TRPO's trust region: every accepted step improves the surrogate within the KL bound, on
// real CartPole and Pendulum rollouts (discrete and Gaussian policies).
#include <gtest/gtest.h>

#include "actor/rollout_collector.hpp"
#include "envs/registry.hpp"
#include "learner/trpo.hpp"

using namespace ddsrl;

TEST(Trpo, AcceptedStepsImproveTheSurrogateWithinTheTrustRegion) {
  for (const char* id : {"CartPole-v1", "Pendulum-v1"}) {
    auto env = envs::make_vector_env(id, 2);
    core::PolicySpec spec;
    spec.obs_dim = env->obs_dim();
    spec.discrete = env->spec().action_space.is_discrete();
    spec.action_dim = spec.discrete ? env->spec().action_space.n : env->spec().action_space.flat_size();
    core::ActorCritic policy(spec, 1);
    actor::RolloutCollector collector(*env, policy, 256, 2);
    learner::TrpoConfig config;
    config.max_kl = 0.01f;
    learner::Trpo trpo(policy, config, 3);
    core::Rollout rollout;
    int accepted = 0;
    for (int i = 0; i < 8; ++i) {
      collector.collect(rollout);
      const learner::TrpoStats stats = trpo.update(rollout);
      if (stats.line_search_steps >= 0) {
        ++accepted;
        EXPECT_LE(stats.kl, config.max_kl * 1.0001f) << id;
        EXPECT_GT(stats.surrogate_gain, 0.0f) << id;
      }
    }
    EXPECT_GE(accepted, 6) << id;
  }
}
