#include "envs/registry.hpp"

#include <functional>

#include "envs/acrobot.hpp"
#include "envs/cart_double_pole.hpp"
#include "envs/cartpole.hpp"
#include "envs/mountain_car.hpp"
#include "envs/mountain_car_continuous.hpp"
#include "envs/pendulum.hpp"
#include "envs/reaction_diffusion.hpp"

namespace ddsrl::envs {
namespace {

struct Entry {
  EnvInfo info;
  std::function<std::unique_ptr<Env>(EnvOptions&)> make;
  std::function<std::unique_ptr<VectorEnv>(int, EnvOptions&)> make_vector;
};

// `configure` reads the options once and returns a factory for identically configured envs.
template <class E, class Configure>
Entry entry(std::string summary, Configure configure) {
  auto make = [configure](EnvOptions& o) -> std::unique_ptr<Env> { return configure(o)(); };
  auto make_vector = [configure](int k, EnvOptions& o) -> std::unique_ptr<VectorEnv> {
    std::function<std::unique_ptr<E>()> factory = configure(o);
    return VectorEnvOf<E>::make(k, factory);
  };
  return Entry{{E::kId, std::move(summary)}, make, make_vector};
}

template <class E>
auto no_options() {
  return [](EnvOptions&) { return [] { return std::make_unique<E>(); }; };
}

const std::vector<Entry>& entries() {
  static const std::vector<Entry> table = {
      entry<CartPole>("balance a pole on a cart; Discrete(2); Gymnasium classic control",
                      no_options<CartPole>()),
      entry<Pendulum>("swing up a pendulum; Box(1) torque; Gymnasium classic control",
                      [](EnvOptions& o) {
                        const double g = o.number("g", Pendulum::default_g, 0.0, 1000.0);
                        return [g] { return std::make_unique<Pendulum>(g); };
                      }),
      entry<Acrobot>("swing a two-link arm up; Discrete(3); Gymnasium classic control",
                     no_options<Acrobot>()),
      entry<MountainCar>("drive an underpowered car up a hill; Discrete(3); Gymnasium classic control",
                         no_options<MountainCar>()),
      entry<MountainCarContinuous>(
          "mountain car with a continuous force; Box(1); Gymnasium classic control",
          no_options<MountainCarContinuous>()),
      entry<ReactionDiffusion>(
          "stabilize an unstable reaction-diffusion PDE (stiff, implicit); Box(M) actuators",
          [](EnvOptions& o) {
            ReactionDiffusion::Config c;
            c.n = o.integer("n", c.n, 2, 1 << 20);
            c.actuators = o.integer("actuators", c.actuators, 1, 1 << 20);
            c.sensors = o.integer("sensors", c.sensors, 1, 1 << 20);
            c.nu = o.number("nu", c.nu, 1e-9, 1e9);
            c.lambda = o.number("lambda", c.lambda, -1e9, 1e9);
            c.alpha = o.number("alpha", c.alpha, 0.0, 1e9);
            c.max_action = o.number("max_action", c.max_action, 1e-9, 1e9);
            c.dt = o.number("dt", c.dt, 1e-9, 1e3);
            c.substeps = o.integer("substeps", c.substeps, 1, 1 << 20);
            c.cubic = o.flag("cubic", c.cubic);
            c.scheme = o.choice("scheme", "backward_euler", {"backward_euler", "crank_nicolson"}) ==
                               "crank_nicolson"
                           ? ReactionDiffusion::Scheme::kCrankNicolson
                           : ReactionDiffusion::Scheme::kBackwardEuler;
            c.max_episode_steps = o.integer("max_episode_steps", c.max_episode_steps, 1, 1 << 30);
            ReactionDiffusion probe(c);  // validates the combination now, not at first use
            return [c] { return std::make_unique<ReactionDiffusion>(c); };
          }),
      entry<CartDoublePole>(
          "balance a double inverted pendulum on a cart (Lagrangian dynamics); Box(1) force",
          [](EnvOptions& o) {
            CartDoublePole::Config c;
            c.cart_friction = o.number("cart_friction", c.cart_friction, 0.0, 1e6);
            c.joint_friction = o.number("joint_friction", c.joint_friction, 0.0, 1e6);
            c.max_force = o.number("max_force", c.max_force, 1e-9, 1e9);
            c.dt = o.number("dt", c.dt, 1e-9, 10.0);
            c.integrator = o.choice("integrator", "dopri", {"dopri", "rk4"}) == "rk4"
                               ? CartDoublePole::Integrator::kRk4
                               : CartDoublePole::Integrator::kDormandPrince;
            c.rtol = o.number("rtol", c.rtol, 1e-15, 1.0);
            c.atol = o.number("atol", c.atol, 1e-15, 1.0);
            c.max_episode_steps = o.integer("max_episode_steps", c.max_episode_steps, 1, 1 << 30);
            c.swing_up = o.flag("swing_up", c.swing_up);
            return [c] { return std::make_unique<CartDoublePole>(c); };
          }),
  };
  return table;
}

const Entry& find(const std::string& id) {
  for (const Entry& e : entries()) {
    if (e.info.id == id) return e;
  }
  std::string valid;
  for (const Entry& e : entries()) valid += (valid.empty() ? "" : ", ") + e.info.id;
  throw EnvError("unknown environment '" + shown(id) + "' (valid: " + valid + ")");
}

}  // namespace

const std::vector<EnvInfo>& registered_envs() {
  static const std::vector<EnvInfo> infos = [] {
    std::vector<EnvInfo> v;
    for (const Entry& e : entries()) v.push_back(e.info);
    return v;
  }();
  return infos;
}

std::unique_ptr<Env> make_env(const std::string& id, EnvOptions options) {
  const Entry& e = find(id);
  options.set_context(id);
  auto env = e.make(options);
  options.expect_all_used();
  return env;
}

std::unique_ptr<VectorEnv> make_vector_env(const std::string& id, int k, EnvOptions options) {
  const Entry& e = find(id);
  options.set_context(id);
  auto env = e.make_vector(k, options);
  options.expect_all_used();
  return env;
}

}  // namespace ddsrl::envs
