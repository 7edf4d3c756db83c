// CartPole-v1 as in Gymnasium (gymnasium/envs/classic_control/cartpole.py), after Barto, Sutton
// and Anderson (1983): push a cart left or right to keep a pole upright.
//
// State [x, x_dot, theta, theta_dot] in double; observation the same four as float.
// Action Discrete(2): 0 pushes left, 1 pushes right. Reward +1 every step, also the one that
// terminates. Terminated when |x| > 2.4 or |theta| > 12 degrees; truncated at 500 steps.
// Initial state uniform on [-0.05, 0.05]^4. Explicit Euler with tau = 0.02 s.
#pragma once

#include <Eigen/Core>
#include <numbers>

#include "envs/env.hpp"
#include "envs/ode/explicit_euler.hpp"

namespace ddsrl::envs {

class CartPole final : public Env {
 public:
  static constexpr const char* kId = "CartPole-v1";
  static constexpr double gravity = 9.8;
  static constexpr double masscart = 1.0;
  static constexpr double masspole = 0.1;
  static constexpr double total_mass = masspole + masscart;
  static constexpr double length = 0.5;  // half the pole's length
  static constexpr double polemass_length = masspole * length;
  static constexpr double force_mag = 10.0;
  static constexpr double tau = 0.02;  // seconds between state updates
  static constexpr double theta_threshold_radians = 12 * 2 * std::numbers::pi / 360;
  static constexpr double x_threshold = 2.4;
  static constexpr int max_episode_steps = 500;

  using State = Eigen::Vector4d;

  CartPole();

  StepResult step(const Action& action, std::span<float> obs) override;
  std::vector<double> state() const override;
  void observe(std::span<float> obs) const override;

 private:
  void draw_initial_state(Rng& rng) override;
  void assign_state(std::span<const double> state) override;
  State state_ = State::Zero();
  ode::ExplicitEuler<State> integrator_;
};

}  // namespace ddsrl::envs
