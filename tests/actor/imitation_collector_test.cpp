// The actor side of imitation through the fleet (actor/imitation_collector.hpp): the expert
// labels every step of the env it is given, in that env's state; what is executed is the
// expert's action (bc, DAgger's first chunk), the policy's deterministic action (DAgger after
// it, with beta 0), a mix at rate beta^i (DAgger), or the expert's with noise (DART), each
// checked against a second set of environments driven by hand with the same actions; hostile
// settings and experts are refused.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "actor/behaviour.hpp"
#include "actor/imitation_collector.hpp"
#include "envs/registry.hpp"

using namespace ddsrl;

namespace {

constexpr int kEnvs = 3, kSteps = 40;

core::PolicySpec spec_of(const envs::VectorEnv& env) {
  core::PolicySpec s;
  s.obs_dim = env.obs_dim();
  s.discrete = env.spec().action_space.is_discrete();
  s.action_dim = s.discrete ? env.spec().action_space.n : env.spec().action_space.flat_size();
  s.hidden = {8};
  return s;
}

// A state-feedback expert that checks it is given the env whose observation it labels:
// CartPole pushes toward the pole's lean, Pendulum applies -2 theta_dot (sometimes beyond the
// box, to see the label clipped).
actor::ExpertFactory expert(int* calls) {
  return [calls]() -> actor::Expert {
    return [calls](const envs::Env& env, std::span<const float> obs, std::int64_t& d, std::vector<float>& u) {
      ++*calls;
      std::vector<float> seen(obs.size());
      env.observe(seen);
      if (!std::equal(seen.begin(), seen.end(), obs.begin())) throw std::logic_error("the expert got another env's obs");
      const std::vector<double> s = env.state();
      if (env.spec().action_space.is_discrete()) {
        d = s[2] > 0 ? 1 : 0;
      } else {
        u.assign(1, static_cast<float>(-2.0 * s[1]));
      }
    };
  };
}

// What the test expert does for observation `obs` of the env in `state`.
double expert_action(const envs::Env& env) {
  const std::vector<double> s = env.state();
  return env.spec().action_space.is_discrete() ? (s[2] > 0 ? 1 : 0) : std::clamp(-2.0 * s[1], -2.0, 2.0);
}

core::ActingSpec spec(const std::string& method, int steps = kSteps) {
  core::ActingSpec a;
  a.behaviour = "imitation";
  a.imitation_method = method;
  a.rollout_steps = steps;
  return a;
}

}  // namespace

TEST(ImitationCollector, LabelsAreTheExpertsAndBehaviourCloningExecutesThem) {
  for (const char* id : {"CartPole-v1", "Pendulum-v1"}) {
    auto env = envs::make_vector_env(id, kEnvs), twin = envs::make_vector_env(id, kEnvs);
    core::ActorCritic policy(spec_of(*env), 1);
    int calls = 0;
    actor::ImitationCollector c(*env, policy, spec("bc"), expert(&calls), 5);
    twin->reset(5);
    const bool discrete = env->spec().action_space.is_discrete();
    core::Rollout r;
    for (int round = 0; round < 2; ++round) {
      c.collect(r);
      ASSERT_EQ(r.size(), kSteps * kEnvs);
      for (int t = 0; t < kSteps; ++t) {
        std::vector<std::int32_t> da(kEnvs);
        std::vector<float> ca(kEnvs);
        for (int i = 0; i < kEnvs; ++i) {
          const int n = t * kEnvs + i;
          for (int k = 0; k < env->obs_dim(); ++k) ASSERT_EQ(r.obs(k, n), twin->obs()[i * env->obs_dim() + k]) << id << t;
          const double want = expert_action(twin->env(i));
          if (discrete) {
            EXPECT_EQ(r.discrete_actions[n], static_cast<int>(want)) << id;
            da[i] = static_cast<std::int32_t>(want);
          } else {
            EXPECT_FLOAT_EQ(r.continuous_actions(0, n), static_cast<float>(want)) << id;  // clipped to the box
            ca[i] = static_cast<float>(want);
          }
        }
        if (discrete) {
          twin->step(std::span<const std::int32_t>(da));
        } else {
          twin->step(std::span<const float>(ca));
        }
        for (int i = 0; i < kEnvs; ++i) {
          EXPECT_EQ(r.reward[t * kEnvs + i], twin->rewards()[i]);
          EXPECT_EQ(r.terminated[t * kEnvs + i], twin->terminated()[i]);
        }
      }
      EXPECT_EQ(c.metrics().at(0).value, 1.0) << "the expert drove every step";
    }
    EXPECT_EQ(calls, 2 * kSteps * kEnvs);
    EXPECT_EQ(c.env_steps(), 2L * kSteps * kEnvs);
    EXPECT_EQ(r.log_prob.cwiseAbs().sum(), 0.0f);
  }
}

TEST(ImitationCollector, DaggerDrivesWithThePolicyAfterTheFirstChunk) {
  for (const char* id : {"CartPole-v1", "Pendulum-v1"}) {
    auto env = envs::make_vector_env(id, kEnvs), twin = envs::make_vector_env(id, kEnvs);
    core::ActorCritic policy(spec_of(*env), 2);
    int calls = 0;
    actor::ImitationCollector c(*env, policy, spec("dagger"), expert(&calls), 6);
    twin->reset(6);
    const bool discrete = env->spec().action_space.is_discrete();
    core::Rollout r;
    c.collect(r);  // round 0: the expert's, as bc
    EXPECT_EQ(c.metrics().at(0).value, 1.0);
    for (int t = 0; t < kSteps; ++t) {
      std::vector<std::int32_t> da(kEnvs);
      std::vector<float> ca(kEnvs);
      for (int i = 0; i < kEnvs; ++i) {
        da[i] = static_cast<std::int32_t>(expert_action(twin->env(i)));
        ca[i] = static_cast<float>(expert_action(twin->env(i)));
      }
      if (discrete) twin->step(std::span<const std::int32_t>(da));
      if (!discrete) twin->step(std::span<const float>(ca));
    }
    c.collect(r);  // round 1, beta 0: the policy alone; the expert still labels
    EXPECT_EQ(c.metrics().at(0).value, 0.0);
    int disagree = 0;
    for (int t = 0; t < kSteps; ++t) {
      const Eigen::Map<const Eigen::MatrixXf> obs(twin->obs().data(), env->obs_dim(), kEnvs);
      ASSERT_EQ(Eigen::MatrixXf(r.obs.middleCols(t * kEnvs, kEnvs)), Eigen::MatrixXf(obs)) << id << " step " << t;
      std::vector<int> d;
      Eigen::MatrixXf u;
      policy.act_deterministic(obs, d, u);
      for (int i = 0; i < kEnvs; ++i) {
        const double label = expert_action(twin->env(i));
        if (discrete) {
          EXPECT_EQ(r.discrete_actions[t * kEnvs + i], static_cast<int>(label));
          disagree += d[i] != static_cast<int>(label);
        } else {
          EXPECT_FLOAT_EQ(r.continuous_actions(0, t * kEnvs + i), static_cast<float>(label));
          u(0, i) = std::clamp(u(0, i), -2.0f, 2.0f);
          disagree += std::abs(u(0, i) - label) > 1e-3;
        }
      }
      if (discrete) twin->step(std::span<const std::int32_t>(d.data(), d.size()));
      if (!discrete) twin->step(std::span<const float>(u.data(), static_cast<std::size_t>(u.size())));
    }
    EXPECT_GT(disagree, 0) << id << ": the untrained policy is not the expert (the test can fail)";
  }
}

TEST(ImitationCollector, DaggerFollowsTheExpertAtRateBetaToTheRound) {
  auto env = envs::make_vector_env("Pendulum-v1", 4);
  core::ActorCritic policy(spec_of(*env), 3);
  int calls = 0;
  core::ActingSpec s = spec("dagger", 500);
  s.imitation_beta = 0.5;
  actor::ImitationCollector c(*env, policy, s, expert(&calls), 7);
  core::Rollout r;
  for (double expected : {1.0, 0.5, 0.25, 0.125}) {
    c.collect(r);
    EXPECT_NEAR(c.metrics().at(0).value, expected, 0.04) << "round " << c.rounds() - 1;
  }
}

TEST(ImitationCollector, DartInjectsNoiseIntoWhatIsExecutedNotIntoTheLabels) {
  auto clean = envs::make_vector_env("Pendulum-v1", kEnvs), noisy = envs::make_vector_env("Pendulum-v1", kEnvs);
  core::ActorCritic policy(spec_of(*clean), 4);
  int calls = 0;
  core::ActingSpec dart = spec("dart");
  dart.imitation_noise = 0.0;
  actor::ImitationCollector bc(*clean, policy, spec("bc"), expert(&calls), 8), quiet(*noisy, policy, dart, expert(&calls), 8);
  core::Rollout a, b;
  bc.collect(a);
  quiet.collect(b);
  EXPECT_EQ(a.obs, b.obs) << "DART without noise is behaviour cloning";
  auto noisy_env = envs::make_vector_env("Pendulum-v1", kEnvs);
  dart.imitation_noise = 0.5;
  actor::ImitationCollector loud(*noisy_env, policy, dart, expert(&calls), 8);
  core::Rollout n;
  loud.collect(n);
  EXPECT_EQ(a.obs.col(0), n.obs.col(0));
  EXPECT_NE(a.obs, n.obs) << "the noise moved the states";
  // The labels are the clean expert's action in the states the noise led to.
  for (int j = 0; j < n.size(); ++j) {
    const float theta_dot = n.obs(2, j);
    EXPECT_NEAR(n.continuous_actions(0, j), std::clamp(-2.0f * theta_dot, -2.0f, 2.0f), 1e-5f) << j;
  }
}

TEST(ImitationCollector, RefusesHostileSettingsAndExperts) {
  auto env = envs::make_vector_env("CartPole-v1", 2);
  core::ActorCritic policy(spec_of(*env), 1);
  int calls = 0;
  auto make = [&](core::ActingSpec s, actor::ExpertFactory e) { actor::ImitationCollector c(*env, policy, s, e, 1); };
  EXPECT_THROW(make(spec("bcx"), expert(&calls)), std::invalid_argument);
  EXPECT_THROW(make(spec("bc", 0), expert(&calls)), std::invalid_argument);
  core::ActingSpec s = spec("dagger");
  for (double bad : {-0.1, 1.5, std::nan("")}) {
    s.imitation_beta = bad;
    EXPECT_THROW(make(s, expert(&calls)), std::invalid_argument) << bad;
  }
  s = spec("dart");
  for (double bad : {-1.0, 1.5, std::nan(""), HUGE_VAL}) {  // discrete: a probability
    s.imitation_noise = bad;
    EXPECT_THROW(make(s, expert(&calls)), std::invalid_argument) << bad;
  }
  EXPECT_THROW(make(spec("bc"), {}), std::invalid_argument);
  EXPECT_THROW(actor::make_behaviour(spec("dagger"), {}, *env, policy, 1), std::invalid_argument) << "no expert given";
  // An expert's action outside the space is an error, not a label.
  actor::ExpertFactory wrong = [] {
    return [](const envs::Env&, std::span<const float>, std::int64_t& d, std::vector<float>&) { d = 7; };
  };
  actor::ImitationCollector c(*env, policy, spec("bc"), wrong, 1);
  core::Rollout r;
  EXPECT_THROW(c.collect(r), std::runtime_error);
  auto box = envs::make_vector_env("Pendulum-v1", 2);
  core::ActorCritic box_policy(spec_of(*box), 1);
  actor::ExpertFactory not_finite = [] {
    return [](const envs::Env&, std::span<const float>, std::int64_t&, std::vector<float>& u) { u.assign(1, NAN); };
  };
  actor::ImitationCollector nan_expert(*box, box_policy, spec("bc"), not_finite, 1);
  EXPECT_THROW(nan_expert.collect(r), std::runtime_error);
}

TEST(ImitationCollector, CutsCollectionEpisodesAtEpisodeSteps) {
  auto env = envs::make_vector_env("Pendulum-v1", 2);
  core::ActorCritic policy(spec_of(*env), 1);
  int calls = 0;
  core::ActingSpec s = spec("bc", 30);
  s.imitation_episode_steps = 7;
  actor::ImitationCollector c(*env, policy, s, expert(&calls), 2);
  core::Rollout r;
  c.collect(r);
  for (int t = 0; t < 30; ++t) {
    for (int i = 0; i < 2; ++i) {
      EXPECT_EQ(r.truncated[t * 2 + i], (t + 1) % 7 == 0) << t;
      EXPECT_EQ(r.terminated[t * 2 + i], 0);
    }
  }
  EXPECT_EQ(env->env(0).elapsed_steps(), 30 % 7);
  EXPECT_EQ(c.episodes(), 0) << "a cut episode is not an episode of the task";
  s.imitation_episode_steps = -1;
  EXPECT_THROW(actor::ImitationCollector(*env, policy, s, expert(&calls), 2), std::invalid_argument);
}
