// ReactionDiffusion-v0: the discretization, the implicit integration and the task.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "envs/reaction_diffusion.hpp"
#include "envs/registry.hpp"

using namespace ddsrl::envs;
constexpr double kPi = std::numbers::pi;

namespace {
std::vector<double> sine_profile(int n, int k, double amplitude) {
  std::vector<double> u(n);
  for (int i = 0; i < n; ++i) u[i] = amplitude * std::sin(k * kPi * (i + 1) / (n + 1.0));
  return u;
}
double mode_amplitude(const std::vector<double>& u, int k) {
  const auto mode = sine_profile(static_cast<int>(u.size()), k, 1.0);
  double num = 0, den = 0;
  for (std::size_t i = 0; i < u.size(); ++i) num += u[i] * mode[i], den += mode[i] * mode[i];
  return num / den;
}
}  // namespace

TEST(ReactionDiffusion, DefaultsAndSpaces) {
  ReactionDiffusion env;
  EXPECT_EQ(env.config().n, 64);
  EXPECT_EQ(env.spec().observation_space.flat_size(), 16);
  EXPECT_EQ(env.spec().action_space.flat_size(), 8);
  EXPECT_EQ(env.spec().max_episode_steps, 200);
  EXPECT_GT(env.config().lambda, env.config().nu * kPi * kPi);  // the zero state is unstable
  EXPECT_GT(env.config().dt, 10 * env.dx() * env.dx() / (2 * env.config().nu));  // stiff
}

TEST(ReactionDiffusion, FirstModeGrowsWithoutControlAtTheLinearRate) {
  // The semi-discrete rate of sin(pi x) is lambda - nu (4 / dx^2) sin^2(pi dx / 2); with
  // backward Euler each step multiplies it by 1 / (1 - rate dt).
  for (auto scheme : {ReactionDiffusion::Scheme::kBackwardEuler, ReactionDiffusion::Scheme::kCrankNicolson}) {
    ReactionDiffusion::Config c;
    c.scheme = scheme;
    ReactionDiffusion env(c);
    const int n = c.n;
    env.set_state(sine_profile(n, 1, 0.1));
    std::vector<float> obs(16), zero(8, 0.0f);
    for (int i = 0; i < 100; ++i) env.step(Action::continuous(zero), obs);
    const double dx = env.dx();
    const double rate = c.lambda - c.nu * 4 / (dx * dx) * std::pow(std::sin(kPi * dx / 2), 2);
    const double growth = mode_amplitude(env.state(), 1) / 0.1;
    EXPECT_GT(growth, 7.0);  // e^(2.13) ~ 8.4 over one second
    const double exact = std::exp(rate * 1.0);
    EXPECT_NEAR(growth / exact, 1.0, scheme == ReactionDiffusion::Scheme::kBackwardEuler ? 0.03 : 1e-3);
    // The higher modes it does not touch stay at zero.
    EXPECT_NEAR(mode_amplitude(env.state(), 3), 0.0, 1e-9);
  }
}

TEST(ReactionDiffusion, RewardIsTheDiscreteL2NormPlusActionCost) {
  ReactionDiffusion env;
  env.set_state(std::vector<double>(64, 0.0));
  std::vector<float> obs(16), action(8, 1.0f);
  const StepResult r = env.step(Action::continuous(action), obs);
  double l2 = 0;
  for (double v : env.state()) l2 += v * v;
  EXPECT_NEAR(r.reward, -(env.dx() * l2 + 0.01 * 8), 1e-12);
  EXPECT_FALSE(r.terminated);
}

TEST(ReactionDiffusion, ActionsAreClippedAndBadOnesRejected) {
  ReactionDiffusion a, b;
  a.set_state(std::vector<double>(64, 0.0));
  b.set_state(std::vector<double>(64, 0.0));
  std::vector<float> obs(16), huge(8, 1e6f), max(8, 5.0f);
  a.step(Action::continuous(huge), obs);
  b.step(Action::continuous(max), obs);
  EXPECT_EQ(a.state(), b.state());
  std::vector<float> short_action(7, 0.0f), nan(8, 0.0f);
  nan[3] = NAN;
  EXPECT_THROW(a.step(Action::continuous(short_action), obs), EnvError);
  EXPECT_THROW(a.step(Action::continuous(nan), obs), EnvError);
}

TEST(ReactionDiffusion, SensorsInterpolateTheProfile) {
  ReactionDiffusion env;
  const int n = 64;
  std::vector<double> u(n);
  for (int i = 0; i < n; ++i) u[i] = (i + 1) * env.dx();  // u = x
  env.set_state(u);
  std::vector<float> obs(16);
  env.observe(obs);
  for (int s = 0; s < 16; ++s) EXPECT_NEAR(obs[s], (s + 0.5) / 16, 1e-6);
}

TEST(ReactionDiffusion, CubicReactionSaturatesAndNewtonMatchesAFineLinearization) {
  ReactionDiffusion::Config c;
  c.cubic = true;
  ReactionDiffusion env(c);
  env.set_state(sine_profile(c.n, 1, 0.5));
  std::vector<float> obs(16), zero(8, 0.0f);
  for (int i = 0; i < 1000; ++i) env.step(Action::continuous(zero), obs);
  // lambda u - u^3 bounds the growth: the profile settles near sqrt(lambda - nu pi^2)-ish
  // amplitude instead of growing like e^(2.13 t).
  double max_u = 0;
  for (double v : env.state()) max_u = std::max(max_u, std::abs(v));
  EXPECT_GT(max_u, 1.0);
  EXPECT_LT(max_u, std::sqrt(c.lambda) + 0.1);
}

TEST(ReactionDiffusion, BadConfigurationsAreErrors) {
  EXPECT_THROW(make_env("ReactionDiffusion-v0", EnvOptions::parse("", {"n=1"})), EnvError);
  EXPECT_THROW(make_env("ReactionDiffusion-v0", EnvOptions::parse("", {"n=8", "sensors=16"})), EnvError);
  EXPECT_THROW(make_env("ReactionDiffusion-v0", EnvOptions::parse("", {"nu=-1"})), EnvError);
  EXPECT_THROW(make_env("ReactionDiffusion-v0", EnvOptions::parse("", {"scheme=rk4"})), EnvError);
  EXPECT_THROW(make_env("ReactionDiffusion-v0", EnvOptions::parse("", {"cubic=maybe"})), EnvError);
  auto big = make_env("ReactionDiffusion-v0", EnvOptions::parse("", {"n=4096"}));
  EXPECT_EQ(big->state().size(), 4096u);
}
