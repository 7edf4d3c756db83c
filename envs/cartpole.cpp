#include "envs/cartpole.hpp"

#include <cmath>
#include <limits>

#include "envs/numpy_math.hpp"

namespace ddsrl::envs {

namespace {
constexpr float kFloatMax = std::numeric_limits<float>::max();
// Gymnasium's bounds: twice the termination thresholds, float32 max for the velocities.
constexpr float kXHigh = static_cast<float>(CartPole::x_threshold * 2);
constexpr float kThetaHigh = static_cast<float>(CartPole::theta_threshold_radians * 2);
}  // namespace

CartPole::CartPole()
    : Env({kId,
           Space::box({-kXHigh, -kFloatMax, -kThetaHigh, -kFloatMax},
                      {kXHigh, kFloatMax, kThetaHigh, kFloatMax}),
           Space::discrete(2), max_episode_steps}, 4) {}

void CartPole::draw_initial_state(Rng& rng) {
  for (int i = 0; i < 4; ++i) state_[i] = rng.uniform(-0.05, 0.05);
}

StepResult CartPole::step(const Action& action, std::span<float> obs) {
  check_discrete(action);
  const double force = action.index == 1 ? force_mag : -force_mag;
  // The equations of motion in Gymnasium's order of operations.
  auto derivative = [force](double, const State& s, State& ds) {
    const double theta = s[2], theta_dot = s[3];
    const double costheta = numpy_math::cos(theta), sintheta = numpy_math::sin(theta);
    const double temp = (force + polemass_length * (theta_dot * theta_dot) * sintheta) / total_mass;
    const double thetaacc =
        (gravity * sintheta - costheta * temp) /
        (length * (4.0 / 3.0 - masspole * (costheta * costheta) / total_mass));
    const double xacc = temp - polemass_length * thetaacc * costheta / total_mass;
    ds << s[1], xacc, theta_dot, thetaacc;
  };
  integrator_.step(derivative, 0.0, state_, tau);
  observe(obs);

  const double x = state_[0], theta = state_[2];
  StepResult r;
  r.terminated = x < -x_threshold || x > x_threshold || theta < -theta_threshold_radians ||
                 theta > theta_threshold_radians;
  r.truncated = tick();
  r.reward = 1.0;
  return r;
}

std::vector<double> CartPole::state() const { return {state_.data(), state_.data() + 4}; }

void CartPole::assign_state(std::span<const double> s) {
  state_ = Eigen::Map<const State>(s.data());
}

void CartPole::observe(std::span<float> obs) const {
  Eigen::Map<Eigen::Vector4f>(obs.data()) = state_.cast<float>();
}

}  // namespace ddsrl::envs
