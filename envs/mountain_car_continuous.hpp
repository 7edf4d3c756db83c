// MountainCarContinuous-v0 as in Gymnasium
// (gymnasium/envs/classic_control/continuous_mountain_car.py): the mountain car with a
// continuous engine force.
//
// State [position, velocity], stored in float after every step as Gymnasium stores it;
// observation the same. Action Box(1) in [-1, 1]; the force is clipped to it, the action
// cost is not. Reward 100 on reaching the goal minus 0.1 action^2 every step. Terminated when
// position >= 0.45 with velocity >= 0; truncated at 999 steps. Initial position uniform on
// [-0.6, -0.4], velocity 0.
#pragma once

#include <Eigen/Core>

#include "envs/env.hpp"

namespace ddsrl::envs {

class MountainCarContinuous final : public Env {
 public:
  static constexpr const char* kId = "MountainCarContinuous-v0";
  static constexpr double min_action = -1.0;
  static constexpr double max_action = 1.0;
  static constexpr double min_position = -1.2;
  static constexpr double max_position = 0.6;
  static constexpr double max_speed = 0.07;
  static constexpr double goal_position = 0.45;  // was 0.5 in gym, 0.45 in Arnaud de Broissia's version
  static constexpr double goal_velocity = 0.0;
  static constexpr double power = 0.0015;
  static constexpr int max_episode_steps = 999;

  MountainCarContinuous();

  StepResult step(const Action& action, std::span<float> obs) override;
  std::vector<double> state() const override;
  void observe(std::span<float> obs) const override;

 private:
  void draw_initial_state(Rng& rng) override;
  void assign_state(std::span<const double> state) override;
  Eigen::Vector2d state_ = Eigen::Vector2d::Zero();
};

}  // namespace ddsrl::envs
