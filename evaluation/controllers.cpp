#include "evaluation/controllers.hpp"

#include <algorithm>
#include <cmath>
#include <memory>

#include "envs/lqr.hpp"
#include "envs/registry.hpp"
#include "evaluation/grid_dp_controller.hpp"
#include "evaluation/ilqr_controller.hpp"
#include "evaluation/mpc_controller.hpp"

namespace ddsrl::evaluation {
namespace {

Controller discrete(std::string name, std::function<std::int64_t(std::span<const float>)> f) {
  return {std::move(name), [f](std::span<const float> o, std::int64_t& d, std::vector<float>&) {
            d = f(o);
          }};
}

Controller continuous(std::string name, std::function<float(std::span<const float>)> f) {
  return {std::move(name), [f](std::span<const float> o, std::int64_t&, std::vector<float>& c) {
            c.assign(1, f(o));
          }};
}

}  // namespace

Controller demo_controller(envs::Env& env) {
  const std::string& id = env.spec().id;
  if (id == "CartPole-v1") {
    // PD on the pole angle with a weak pull of the cart back to the centre.
    return discrete("PD on angle", [](std::span<const float> o) -> std::int64_t {
      return 10.0f * o[2] + 2.0f * o[3] + 0.1f * o[0] + 0.5f * o[1] > 0.0f ? 1 : 0;
    });
  }
  if (id == "Pendulum-v1") {
    // Energy pumping far from the top, PD near it.
    return continuous("energy swing-up + PD", [](std::span<const float> o) {
      const double theta = std::atan2(o[1], o[0]), thdot = o[2];
      if (std::cos(theta) > 0.85) return static_cast<float>(std::clamp(-12.0 * theta - 2.5 * thdot, -2.0, 2.0));
      const double energy = 0.5 * thdot * thdot + 15.0 * (std::cos(theta) - 1.0);  // 0 upright at rest
      return static_cast<float>(energy < 0.0 ? (thdot >= 0.0 ? 2.0 : -2.0) : 0.0);
    });
  }
  if (id == "Acrobot-v1") {
    // Pump energy: torque along the second joint's motion relative to the first link's swing.
    return discrete("energy pumping", [](std::span<const float> o) -> std::int64_t {
      return o[5] >= 0.0f ? 2 : 0;
    });
  }
  if (id == "MountainCar-v0") {
    return discrete("push along velocity", [](std::span<const float> o) -> std::int64_t {
      return o[1] >= 0.0f ? 2 : 0;
    });
  }
  if (id == "MountainCarContinuous-v0") {
    return continuous("push along velocity",
                      [](std::span<const float> o) { return o[1] >= 0.0f ? 1.0f : -1.0f; });
  }
  if (id == "ReactionDiffusion-v0" || id == "CartDoublePole-v0") {
    // LQR on the full state, linearized around zero; costs as in the reward (the PDE) or a
    // standard weighting of position, angles and rates (the double pendulum).
    const auto n = static_cast<Eigen::Index>(env.state().size());
    const auto m = static_cast<Eigen::Index>(env.spec().action_space.flat_size());
    envs::LqrProblem problem;
    if (id == "ReactionDiffusion-v0") {
      problem.q = Eigen::MatrixXd::Identity(n, n) / static_cast<double>(n + 1);
      problem.r = 0.01 * Eigen::MatrixXd::Identity(m, m);
    } else {
      problem.q = Eigen::VectorXd((Eigen::VectorXd(6) << 1, 10, 10, 0.1, 0.1, 0.1).finished()).asDiagonal();
      problem.r = 0.01 * Eigen::MatrixXd::Identity(m, m);
    }
    auto lqr = std::make_shared<envs::LqrController>(env, problem);
    return {"LQR (full state)", [lqr, &env](std::span<const float>, std::int64_t&, std::vector<float>& c) {
              lqr->act(env, c);
            }};
  }
  const envs::Space& a = env.spec().action_space;
  if (a.is_discrete()) return discrete("first action", [](std::span<const float>) { return 0; });
  const std::size_t dim = a.low.size();
  return {"zero action", [dim](std::span<const float>, std::int64_t&, std::vector<float>& c) {
            c.assign(dim, 0.0f);
          }};
}

const std::vector<std::string>& controller_names() {
  static const std::vector<std::string> names = {"zero", "lqr", "demo", "ilqr", "mpc", "dp"};
  return names;
}

Controller make_controller(const std::string& name, envs::Env& env, const ControllerOptions& options) {
  const std::string& id = env.spec().id;
  auto twin = [&options] {
    return envs::make_env(options.env_id, envs::EnvOptions::parse(options.env_id, options.env_options));
  };
  if (name == "zero") {
    const std::size_t dim = static_cast<std::size_t>(env.spec().action_space.flat_size());
    return {"zero action", [dim](std::span<const float>, std::int64_t& d, std::vector<float>& c) {
              d = 0;
              c.assign(dim, 0.0f);
            }};
  }
  if (name == "demo") return demo_controller(env);
  if (name == "lqr") {
    Controller controller = demo_controller(env);
    if (controller.name.rfind("LQR", 0) != 0) {
      throw envs::EnvError("controller lqr: none for " + id + " (ReactionDiffusion-v0 and CartDoublePole-v0 have one)");
    }
    return controller;
  }
  if (name == "ilqr") {
    auto ilqr = std::make_shared<IlqrController>(twin(), options.horizon);
    return {"iLQR (plan + feedback)", [ilqr, &env](std::span<const float>, std::int64_t&, std::vector<float>& c) {
              ilqr->act(env, c);
            }};
  }
  if (name == "mpc") {
    auto mpc = std::make_shared<MpcController>(twin(), options.horizon, options.warm_start);
    return {"MPC (receding-horizon iLQR, H = " + std::to_string(mpc->horizon()) + ")",
            [mpc, &env](std::span<const float>, std::int64_t&, std::vector<float>& c) { mpc->act(env, c); }};
  }
  if (name == "dp") {
    auto dp = std::make_shared<GridDpController>(twin());
    return {"dynamic programming on a " + std::to_string(dp->options().angles) + " x " +
                std::to_string(dp->options().speeds) + " grid",
            [dp, &env](std::span<const float>, std::int64_t&, std::vector<float>& c) { dp->act(env, c); }};
  }
  std::string known;
  for (const std::string& n : controller_names()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown controller '" + name + "' (known: " + known + ")");
}

}  // namespace ddsrl::evaluation
