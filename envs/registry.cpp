#include "envs/registry.hpp"

#include <functional>

#include "envs/acrobot.hpp"
#include "envs/cartpole.hpp"
#include "envs/mountain_car.hpp"
#include "envs/mountain_car_continuous.hpp"
#include "envs/pendulum.hpp"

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
  };
  return table;
}

const Entry& find(const std::string& id) {
  for (const Entry& e : entries()) {
    if (e.info.id == id) return e;
  }
  std::string valid;
  for (const Entry& e : entries()) valid += (valid.empty() ? "" : ", ") + e.info.id;
  throw EnvError("unknown environment '" + id + "' (valid: " + valid + ")");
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
