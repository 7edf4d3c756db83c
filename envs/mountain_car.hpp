// MountainCar-v0 as in Gymnasium (gymnasium/envs/classic_control/mountain_car.py), after Moore
// (1990): an underpowered car must rock back and forth to climb out of a valley.
//
// State [position, velocity]; observation the same as float. Action Discrete(3): accelerate
// left, don't, accelerate right. Reward -1 per step. Terminated when position >= 0.5 with
// velocity >= 0; truncated at 200 steps. Initial position uniform on [-0.6, -0.4], velocity 0.
// Velocity clipped to [-0.07, 0.07], position to [-1.2, 0.6]; the left wall stops the car.
#pragma once

#include <Eigen/Core>

#include "envs/env.hpp"

namespace ddsrl::envs {

class MountainCar final : public Env {
 public:
  static constexpr const char* kId = "MountainCar-v0";
  static constexpr double min_position = -1.2;
  static constexpr double max_position = 0.6;
  static constexpr double max_speed = 0.07;
  static constexpr double goal_position = 0.5;
  static constexpr double goal_velocity = 0.0;
  static constexpr double force = 0.001;
  static constexpr double gravity = 0.0025;
  static constexpr int max_episode_steps = 200;

  MountainCar();

  StepResult step(const Action& action, std::span<float> obs) override;
  std::vector<double> state() const override;
  void observe(std::span<float> obs) const override;

 private:
  void draw_initial_state(Rng& rng) override;
  void assign_state(std::span<const double> state) override;
  Eigen::Vector2d state_ = Eigen::Vector2d::Zero();
};

}  // namespace ddsrl::envs
