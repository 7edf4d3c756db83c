#include "envs/mountain_car.hpp"

#include <algorithm>
#include <cmath>

namespace ddsrl::envs {

MountainCar::MountainCar()
    : Env({kId,
           Space::box({static_cast<float>(min_position), static_cast<float>(-max_speed)},
                      {static_cast<float>(max_position), static_cast<float>(max_speed)}),
           Space::discrete(3), max_episode_steps}, 2) {}

void MountainCar::draw_initial_state(Rng& rng) {
  state_ << rng.uniform(-0.6, -0.4), 0.0;
}

StepResult MountainCar::step(const Action& action, std::span<float> obs) {
  check_discrete(action);
  double position = state_[0], velocity = state_[1];
  velocity += static_cast<double>(action.index - 1) * force + std::cos(3 * position) * (-gravity);
  velocity = std::clamp(velocity, -max_speed, max_speed);
  position += velocity;
  position = std::clamp(position, min_position, max_position);
  if (position == min_position && velocity < 0) velocity = 0;
  state_ << position, velocity;
  observe(obs);

  StepResult r;
  r.terminated = position >= goal_position && velocity >= goal_velocity;
  r.reward = -1.0;
  r.truncated = tick();
  return r;
}

std::vector<double> MountainCar::state() const { return {state_[0], state_[1]}; }

void MountainCar::assign_state(std::span<const double> s) {
  state_ << s[0], s[1];
}

void MountainCar::observe(std::span<float> obs) const {
  obs[0] = static_cast<float>(state_[0]);
  obs[1] = static_cast<float>(state_[1]);
}

}  // namespace ddsrl::envs
