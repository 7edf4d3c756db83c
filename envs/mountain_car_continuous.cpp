#include "envs/mountain_car_continuous.hpp"

#include <algorithm>
#include <cmath>

#include "envs/numpy_math.hpp"

namespace ddsrl::envs {

namespace {
// double -> float -> double. Through a volatile because GCC 12's SLP vectorizer (on at -O2)
// deletes the plain round trip `double(float(x))` here, which is a miscompilation: the state
// then kept full double precision and drifted from Gymnasium's.
double round_to_float(double x) {
  volatile float f = static_cast<float>(x);
  return f;
}
}  // namespace

MountainCarContinuous::MountainCarContinuous()
    : Env({kId,
           Space::box({static_cast<float>(min_position), static_cast<float>(-max_speed)},
                      {static_cast<float>(max_position), static_cast<float>(max_speed)}),
           Space::box(1, static_cast<float>(min_action), static_cast<float>(max_action)),
           max_episode_steps}, 2) {}

void MountainCarContinuous::draw_initial_state(Rng& rng) {
  state_ << rng.uniform(-0.6, -0.4), 0.0;
}

StepResult MountainCarContinuous::step(const Action& action, std::span<float> obs) {
  check_box(action);
  const double a = action.values[0];
  double position = state_[0], velocity = state_[1];
  const double f = std::min(std::max(a, min_action), max_action);
  velocity += f * power - 0.0025 * std::cos(3 * position);
  if (velocity > max_speed) velocity = max_speed;
  if (velocity < -max_speed) velocity = -max_speed;
  position += velocity;
  if (position > max_position) position = max_position;
  if (position < min_position) position = min_position;
  if (position == min_position && velocity < 0) velocity = 0;

  StepResult r;
  r.terminated = position >= goal_position && velocity >= goal_velocity;
  r.reward = (r.terminated ? 100.0 : 0.0) - numpy_math::pow2(a) * 0.1;  // math.pow(action[0], 2)
  // Gymnasium keeps this state as float32.
  state_ << round_to_float(position), round_to_float(velocity);
  observe(obs);
  r.truncated = tick();
  return r;
}

std::vector<double> MountainCarContinuous::state() const { return {state_[0], state_[1]}; }

void MountainCarContinuous::assign_state(std::span<const double> s) {
  state_ << s[0], s[1];
}

void MountainCarContinuous::observe(std::span<float> obs) const {
  obs[0] = static_cast<float>(state_[0]);
  obs[1] = static_cast<float>(state_[1]);
}

}  // namespace ddsrl::envs
