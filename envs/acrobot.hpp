// Acrobot-v1 as in Gymnasium (gymnasium/envs/classic_control/acrobot.py), after Sutton (1996) and
// the dynamics of Sutton and Barto's book: two links, torque on the joint between them only;
// swing the tip above the bar.
//
// State [theta1, theta2, dtheta1, dtheta2]; observation [cos theta1, sin theta1, cos theta2,
// sin theta2, dtheta1, dtheta2] as float. Action Discrete(3): torque -1, 0, +1. Reward -1 per
// step, 0 on the terminating step. Terminated when -cos(theta1) - cos(theta1 + theta2) > 1;
// truncated at 500 steps. Initial state uniform on [-0.1, 0.1]^4. One RK4 step of dt = 0.2 s;
// angles wrapped to [-pi, pi], velocities bounded by 4 pi and 9 pi.
#pragma once

#include <Eigen/Core>
#include <numbers>

#include "envs/env.hpp"
#include "envs/ode/rk4.hpp"

namespace ddsrl::envs {

class Acrobot final : public Env {
 public:
  static constexpr const char* kId = "Acrobot-v1";
  static constexpr double dt = 0.2;
  static constexpr double LINK_LENGTH_1 = 1.0;  // [m]
  static constexpr double LINK_LENGTH_2 = 1.0;
  static constexpr double LINK_MASS_1 = 1.0;    // [kg]
  static constexpr double LINK_MASS_2 = 1.0;
  static constexpr double LINK_COM_POS_1 = 0.5;  // [m] position of each link's centre of mass
  static constexpr double LINK_COM_POS_2 = 0.5;
  static constexpr double LINK_MOI = 1.0;  // moment of inertia of both links
  static constexpr double MAX_VEL_1 = 4 * std::numbers::pi;
  static constexpr double MAX_VEL_2 = 9 * std::numbers::pi;
  static constexpr double AVAIL_TORQUE[3] = {-1.0, 0.0, +1.0};
  static constexpr int max_episode_steps = 500;

  using State = Eigen::Vector4d;

  Acrobot();

  StepResult step(const Action& action, std::span<float> obs) override;
  std::vector<double> state() const override;
  void observe(std::span<float> obs) const override;

 private:
  void draw_initial_state(Rng& rng) override;
  void assign_state(std::span<const double> state) override;
  bool terminal() const;

  State state_ = State::Zero();
  ode::Rk4<State> integrator_;
};

}  // namespace ddsrl::envs
