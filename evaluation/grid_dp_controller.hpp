// The `dp` controller of `ddsrl eval`: Pendulum-v1's finite-horizon optimal control by dynamic
// programming on a grid (Bellman's backward induction), as a reference that, unlike MPC, has no
// local optima to fall into: what the best policy can get on given episodes, to within the
// grid's resolution.
//
// The state (theta, theta_dot) is gridded as angles x speeds: theta periodic over [-pi, pi),
// theta_dot over [-max_speed, max_speed] (the environment clips the speed there, so every
// next state is inside), values between grid points interpolated bilinearly. At construction,
// for every grid point and each of `torques` evenly spaced torques on the action box, one step
// of the environment's own step() (a private instance: same id and options, so the same g,
// integrator and clipping) gives the next state and the stage cost (minus the reward); then
//   V_T = 0,   V_t(x) = min_u [cost(x, u) + V_{t+1}(F(x, u))],   t = T - 1, ..., 0,
// T the episode's time limit. Acting at step t from the exact state, it picks the best of
// `act_torques` evenly spaced torques against V_{t+1} through one exact step each (finer than
// the grid's torques: the greedy policy of the DP values). The values are the DP's estimate of
// the optimal cost to go; the returns of the greedy policy are achievable ones, so a lower
// bound on the optimum of each episode.
//
// Costs: the transitions are time-invariant, so they are tabled once (angles * speeds *
// torques of them, 20 bytes each: the next cell and the stage cost in float), then T + 1 value
// grids (4 bytes a point). With the defaults: 103k points, 2.2 M environment steps, 43 MB of
// transitions and 83 MB of values, 1.3 s on one core; each action then 401 steps (0.02 ms).
// Reads the full state (env.state()). Not thread-safe.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "envs/env.hpp"

namespace ddsrl::evaluation {

struct GridDpOptions {
  int angles = 400;        // grid points over theta in [-pi, pi) (periodic)
  int speeds = 257;        // grid points over theta_dot in [-max_speed, max_speed], both ends included
  int torques = 21;        // torques tried at each grid point in the backups
  int act_torques = 401;   // torques tried when acting
};

class GridDpController {
 public:
  // `model_env` is a private instance of the controlled environment (same id and options).
  // Runs the whole backward induction. Throws envs::EnvError for an environment other than
  // Pendulum-v1, std::invalid_argument for grid sizes below 2 (angles below 3) or a grid of
  // more than 2^26 points or transitions or 2^28 values (points times T + 1), before it
  // allocates.
  GridDpController(std::unique_ptr<envs::Env> model_env, GridDpOptions options = {});

  // The greedy action for `env`'s current state at step env.elapsed_steps() (past the
  // horizon: against V_T = 0, the cheapest step).
  void act(const envs::Env& env, std::vector<float>& action);

  // The DP's optimal cost to go from (theta, theta_dot) with `steps_left` steps to go (0 to
  // horizon()): V_{T - steps_left}, interpolated.
  double cost_to_go(int steps_left, double theta, double theta_dot) const;
  int horizon() const { return horizon_; }
  const GridDpOptions& options() const { return options_; }

 private:
  // Where a state falls on the grid: its cell's lower corner and the fractions inside it.
  struct Cell {
    std::int32_t angle, speed;
    float angle_fraction, speed_fraction;
  };
  Cell locate(double theta, double theta_dot) const;
  double value(const std::vector<float>& v, const Cell& c) const;
  // One exact step of the model: next state and stage cost.
  void step(double theta, double theta_dot, float torque, double& next_theta, double& next_speed, double& cost);

  std::unique_ptr<envs::Env> model_;
  GridDpOptions options_;
  int horizon_ = 0;
  double max_speed_ = 0, low_ = 0, high_ = 0;  // speed bound, torque box
  std::vector<Cell> next_;                     // [point * torques + k]
  std::vector<float> cost_;                    // [point * torques + k]
  std::vector<std::vector<float>> values_;     // values_[t][point], t = 0..horizon
  std::vector<float> obs_;
};

}  // namespace ddsrl::evaluation
