// Reference controllers, no learning: the demo's classical feedback laws from the observation,
// the full-state LQR, trajectory optimization on the environment's own model (iLQR, MPC) and
// dynamic programming on a grid (Pendulum-v1).
// They show each environment is solvable, and give a return to hold learners against; the
// imitation learners take them as experts.
#pragma once

#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "envs/env.hpp"
#include "evaluation/episodes.hpp"

namespace ddsrl::evaluation {

struct Controller {
  std::string name;
  ActFn act;
};

// The demo controller for `env` (which it may inspect and linearize; the controller keeps a
// reference, so `env` must outlive it), or a zero/first action when none is known.
Controller demo_controller(envs::Env& env);

// What a controller needs besides the controlled environment: ilqr and mpc plan on a private
// instance of it, made from the same id and options.
struct ControllerOptions {
  std::string env_id;
  std::vector<std::string> env_options;  // key=value
  int horizon = 0;                        // ilqr, mpc: steps planned (0: the controller's default)
  bool warm_start = true;                 // mpc: false plans every step from scratch (mpc_controller.hpp)
};

// The names make_controller knows.
const std::vector<std::string>& controller_names();

// The controller `name` for `env` (an instance of options.env_id with options.env_options; it
// must outlive the controller): "zero" (zero action, or the first for a discrete space), "lqr"
// (ReactionDiffusion-v0, CartDoublePole-v0), "demo" (demo_controller), "ilqr" (ilqr_controller.hpp),
// "mpc" (mpc_controller.hpp) or "dp" (Pendulum-v1, grid_dp_controller.hpp). Throws
// std::invalid_argument for an unknown name and envs::EnvError for a controller the
// environment does not support, naming both.
Controller make_controller(const std::string& name, envs::Env& env, const ControllerOptions& options);

}  // namespace ddsrl::evaluation
