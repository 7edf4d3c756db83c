// The `dp` controller (evaluation/grid_dp_controller.hpp): its backups against a brute force,
// its values against the returns its greedy policy earns, against iLQR on the same start, and
// its contract.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include "envs/registry.hpp"
#include "evaluation/controllers.hpp"
#include "evaluation/grid_dp_controller.hpp"
#include "evaluation/ilqr_controller.hpp"

using namespace ddsrl;
using evaluation::GridDpController;
using evaluation::GridDpOptions;

namespace {

std::unique_ptr<envs::Env> make(const std::string& id) { return envs::make_env(id); }

GridDpOptions small_grid() {
  GridDpOptions o;
  o.angles = 120;
  o.speeds = 81;
  o.torques = 9;
  o.act_torques = 41;
  return o;
}

// Plays one episode from `state` with the controller; returns the return.
double episode(GridDpController& dp, const std::vector<double>& state) {
  auto env = make("Pendulum-v1");
  std::vector<float> obs(3), action;
  env->reset(1, obs);
  env->set_state(state);
  double total = 0.0;
  for (int t = 0; t < 200; ++t) {
    dp.act(*env, action);
    EXPECT_EQ(action.size(), 1u);
    EXPECT_GE(action[0], -2.0f);
    EXPECT_LE(action[0], 2.0f);
    total += env->step(envs::Action::continuous(action), obs).reward;
  }
  return total;
}

}  // namespace

TEST(GridDp, OneStepToGoIsTheCheapestTorqueAtEachGridPoint) {
  GridDpController dp(make("Pendulum-v1"), small_grid());
  auto env = make("Pendulum-v1");
  std::vector<float> obs(3);
  for (int i = 0; i < 120; i += 7) {
    for (int j = 0; j < 81; j += 5) {
      const double theta = -std::numbers::pi + 2 * std::numbers::pi * i / 120, speed = -8.0 + 16.0 * j / 80;
      double best = INFINITY;
      for (int k = 0; k < 9; ++k) {
        const double start[2] = {theta, speed};
        env->set_state(start);
        const float u[1] = {-2.0f + 4.0f * k / 8};
        best = std::min(best, -env->step(envs::Action::continuous(u), obs).reward);
      }
      EXPECT_NEAR(dp.cost_to_go(1, theta, speed), best, 1e-5 * (1 + best)) << theta << ", " << speed;
    }
  }
}

TEST(GridDp, CostToGoGrowsWithTheStepsLeftAndVanishesUpright) {
  GridDpController dp(make("Pendulum-v1"), small_grid());
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> angle(-std::numbers::pi, std::numbers::pi), speed(-8.0, 8.0);
  for (int n = 0; n < 200; ++n) {
    const double th = angle(rng), w = speed(rng);
    EXPECT_EQ(dp.cost_to_go(0, th, w), 0.0);
    double previous = 0.0;
    for (int left = 1; left <= 200; left += 37) {
      const double v = dp.cost_to_go(left, th, w);
      EXPECT_GE(v, previous - 1e-9) << "costs are not negative, so more steps cannot cost less";
      previous = v;
    }
  }
  EXPECT_LT(dp.cost_to_go(200, 0.0, 0.0), 1e-3);                 // upright at rest: stay
  EXPECT_GT(dp.cost_to_go(200, std::numbers::pi, 0.0), 300.0);   // hanging: a swing-up costs
  // Periodic in the angle.
  EXPECT_NEAR(dp.cost_to_go(150, 3.0, 1.0), dp.cost_to_go(150, 3.0 - 2 * std::numbers::pi, 1.0), 1e-4);
}

TEST(GridDp, TheGreedyPolicyEarnsWhatItsValuesPromiseAndNoLessThanIlqr) {
  // Defaults: the grid `ddsrl eval --controller dp` uses.
  GridDpController dp(make("Pendulum-v1"));
  // Hanging down at rest, then three starts from reset's distribution.
  std::vector<std::vector<double>> starts = {{std::numbers::pi, 0.0}};
  auto env = make("Pendulum-v1");
  std::vector<float> obs(3);
  for (std::uint64_t seed : {3u, 4u, 5u}) {
    env->reset(seed, obs);
    starts.push_back(env->state());
  }
  for (const std::vector<double>& s : starts) {
    const double earned = episode(dp, s), promised = -dp.cost_to_go(200, s[0], s[1]);
    EXPECT_NEAR(earned, promised, 0.03 * std::abs(promised) + 1.0) << s[0] << ", " << s[1];
    // iLQR's plan from the same start, followed with its feedback.
    evaluation::IlqrController ilqr(make("Pendulum-v1"), 0);
    auto played = make("Pendulum-v1");
    played->reset(1, obs);
    played->set_state(s);
    std::vector<float> action;
    double ilqr_return = 0.0;
    for (int t = 0; t < 200; ++t) {
      ilqr.act(*played, action);
      ilqr_return += played->step(envs::Action::continuous(action), obs).reward;
    }
    EXPECT_GE(earned, ilqr_return - 0.5) << "the DP lost to a local optimizer from " << s[0] << ", " << s[1];
  }
}

TEST(GridDp, ActsAgainstTheValuesOfTheStepAfter) {
  // At the last step (t = T - 1) what is left is V_T = 0, so the best torque is the cheapest,
  // zero, whatever the state; a step earlier it is not (V_{T-1} counts the next state). An
  // environment at step t is one that took t steps since its reset (set_state zeroes the count).
  GridDpController dp(make("Pendulum-v1"), small_grid());
  std::vector<float> obs(3), action;
  const std::vector<float> zero(1, 0.0f);
  for (const int t : {199, 198}) {
    auto env = make("Pendulum-v1");
    env->reset(9, obs);
    for (int k = 0; k < t; ++k) env->step(envs::Action::continuous(zero), obs);
    ASSERT_EQ(env->elapsed_steps(), t);
    dp.act(*env, action);
    if (t == 199) {
      EXPECT_EQ(action[0], 0.0f) << "at the last step only the torque's own cost is left";
    } else {
      EXPECT_NE(action[0], 0.0f) << "with a step to go the next state's cost counts (hanging, far from upright)";
    }
  }
}

TEST(GridDp, NamesWhatItCannotDo) {
  auto cartpole = make("CartPole-v1");
  try {
    evaluation::make_controller("dp", *cartpole, {"CartPole-v1", {}, 0});
    ADD_FAILURE() << "dp accepted CartPole-v1";
  } catch (const envs::EnvError& e) {
    EXPECT_NE(std::string(e.what()).find("Pendulum-v1"), std::string::npos) << e.what();
  }
  for (GridDpOptions bad : {GridDpOptions{2, 257, 21, 401}, GridDpOptions{400, 1, 21, 401},
                            GridDpOptions{400, 257, 1, 401}, GridDpOptions{400, 257, 21, 0},
                            GridDpOptions{1 << 14, 1 << 13, 21, 401}, GridDpOptions{1 << 13, 1 << 12, 2, 401}}) {
    EXPECT_THROW(GridDpController(make("Pendulum-v1"), bad), std::invalid_argument)
        << bad.angles << " x " << bad.speeds << " x " << bad.torques;
  }
  GridDpController dp(make("Pendulum-v1"), small_grid());
  EXPECT_THROW(dp.cost_to_go(-1, 0.0, 0.0), std::out_of_range);
  EXPECT_THROW(dp.cost_to_go(201, 0.0, 0.0), std::out_of_range);
}
