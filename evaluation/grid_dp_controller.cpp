#include "evaluation/grid_dp_controller.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "envs/pendulum.hpp"

namespace ddsrl::evaluation {

namespace {
constexpr double kPi = std::numbers::pi;
constexpr long kMaxEntries = 1L << 26;  // points, and transitions: 1.3 GB of them at 20 bytes
constexpr long kMaxValues = 1L << 28;   // (T + 1) * points values: 1 GiB
}  // namespace

GridDpController::GridDpController(std::unique_ptr<envs::Env> model_env, GridDpOptions options)
    : model_(std::move(model_env)), options_(options) {
  const envs::EnvSpec& spec = model_->spec();
  if (spec.id != envs::Pendulum::kId) {
    throw envs::EnvError("controller dp: none for " + spec.id + " (Pendulum-v1 has one)");
  }
  const GridDpOptions& o = options_;
  if (o.angles < 3 || o.speeds < 2 || o.torques < 2 || o.act_torques < 2) {
    throw std::invalid_argument("controller dp: grid sizes must be at least 3 angles and 2 speeds and torques");
  }
  const long points = static_cast<long>(o.angles) * o.speeds;
  horizon_ = spec.max_episode_steps;
  if (points > kMaxEntries || points * o.torques > kMaxEntries || points * (horizon_ + 1L) > kMaxValues) {
    throw std::invalid_argument("controller dp: a grid of more than 2^26 points or transitions, or 2^28 values");
  }
  max_speed_ = envs::Pendulum::max_speed;
  low_ = spec.action_space.low[0];
  high_ = spec.action_space.high[0];
  obs_.resize(static_cast<std::size_t>(spec.observation_space.flat_size()));

  // The transitions, once: they do not depend on the step.
  next_.resize(static_cast<std::size_t>(points * o.torques));
  cost_.resize(next_.size());
  for (int i = 0; i < o.angles; ++i) {
    for (int j = 0; j < o.speeds; ++j) {
      const double theta = -kPi + 2 * kPi * i / o.angles;
      const double speed = -max_speed_ + 2 * max_speed_ * j / (o.speeds - 1);
      const std::size_t first = (static_cast<std::size_t>(i) * o.speeds + j) * o.torques;
      for (int k = 0; k < o.torques; ++k) {
        double next_theta = 0, next_speed = 0, cost = 0;
        step(theta, speed, static_cast<float>(low_ + (high_ - low_) * k / (o.torques - 1)), next_theta, next_speed, cost);
        next_[first + k] = locate(next_theta, next_speed);
        cost_[first + k] = static_cast<float>(cost);
      }
    }
  }
  // Backward induction from V_T = 0.
  values_.assign(static_cast<std::size_t>(horizon_) + 1, std::vector<float>(static_cast<std::size_t>(points), 0.0f));
  for (int t = horizon_ - 1; t >= 0; --t) {
    const std::vector<float>& later = values_[t + 1];
    std::vector<float>& now = values_[t];
    for (std::size_t p = 0; p < now.size(); ++p) {
      double best = INFINITY;
      for (std::size_t q = p * o.torques, end = q + o.torques; q < end; ++q) {
        best = std::min(best, cost_[q] + value(later, next_[q]));
      }
      now[p] = static_cast<float>(best);
    }
  }
}

GridDpController::Cell GridDpController::locate(double theta, double theta_dot) const {
  const GridDpOptions& o = options_;
  // theta periodic: the fraction of a turn from -pi, in [0, 1).
  double turn = (theta + kPi) / (2 * kPi);
  turn -= std::floor(turn);
  const double a = turn * o.angles;
  const int angle = std::min(static_cast<int>(a), o.angles - 1);
  const double s = std::clamp((theta_dot + max_speed_) / (2 * max_speed_), 0.0, 1.0) * (o.speeds - 1);
  const int speed = std::min(static_cast<int>(s), o.speeds - 2);
  return {angle, speed, static_cast<float>(a - angle), static_cast<float>(s - speed)};
}

double GridDpController::value(const std::vector<float>& v, const Cell& c) const {
  const int speeds = options_.speeds;
  const int next_angle = c.angle + 1 == options_.angles ? 0 : c.angle + 1;
  const float* lo = v.data() + static_cast<std::size_t>(c.angle) * speeds + c.speed;
  const float* hi = v.data() + static_cast<std::size_t>(next_angle) * speeds + c.speed;
  const double fa = c.angle_fraction, fs = c.speed_fraction;
  return (1 - fa) * ((1 - fs) * lo[0] + fs * lo[1]) + fa * ((1 - fs) * hi[0] + fs * hi[1]);
}

void GridDpController::step(double theta, double theta_dot, float torque, double& next_theta, double& next_speed,
                            double& cost) {
  const double state[2] = {theta, theta_dot};
  model_->set_state(state);
  const float u[1] = {torque};
  cost = -model_->step(envs::Action::continuous(u), obs_).reward;
  const std::vector<double> next = model_->state();
  next_theta = next[0];
  next_speed = next[1];
}

double GridDpController::cost_to_go(int steps_left, double theta, double theta_dot) const {
  if (steps_left < 0 || steps_left > horizon_) {
    throw std::out_of_range("controller dp: " + std::to_string(steps_left) + " steps left, where 0 to " +
                            std::to_string(horizon_) + " can be");
  }
  return value(values_[static_cast<std::size_t>(horizon_ - steps_left)], locate(theta, theta_dot));
}

void GridDpController::act(const envs::Env& env, std::vector<float>& action) {
  const std::vector<double> s = env.state();
  const std::vector<float>& later = values_[static_cast<std::size_t>(std::min(env.elapsed_steps() + 1, horizon_))];
  double best = INFINITY;
  float best_torque = 0.0f;
  for (int k = 0; k < options_.act_torques; ++k) {
    const float torque = static_cast<float>(low_ + (high_ - low_) * k / (options_.act_torques - 1));
    double next_theta = 0, next_speed = 0, cost = 0;
    step(s[0], s[1], torque, next_theta, next_speed, cost);
    const double q = cost + value(later, locate(next_theta, next_speed));
    if (q < best) {
      best = q;
      best_torque = torque;
    }
  }
  action.assign(1, best_torque);
}

}  // namespace ddsrl::evaluation
