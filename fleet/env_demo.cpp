#include "fleet/env_demo.hpp"

#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "envs/registry.hpp"
#include "fleet/demo_controllers.hpp"
#include "fleet/env_bench.hpp"

namespace ddsrl::fleet {
namespace {

struct EpisodeStats {
  double mean = 0.0, std = 0.0;
  double mean_length = 0.0;
};

EpisodeStats rollouts(envs::Env& env, const Controller& controller, int episodes, std::uint64_t seed) {
  std::vector<float> obs(static_cast<std::size_t>(env.spec().observation_space.flat_size()));
  std::vector<float> continuous;
  std::vector<double> returns;
  double steps = 0;
  for (int e = 0; e < episodes; ++e) {
    env.reset(seed + static_cast<std::uint64_t>(e), obs);
    double total = 0.0;
    for (;;) {
      std::int64_t discrete = 0;
      controller.act(obs, discrete, continuous);
      const envs::Action a = env.spec().action_space.is_discrete()
                                 ? envs::Action::discrete(discrete)
                                 : envs::Action::continuous(continuous);
      const envs::StepResult r = env.step(a, obs);
      total += r.reward;
      ++steps;
      if (r.terminated || r.truncated) break;
    }
    returns.push_back(total);
  }
  EpisodeStats s;
  for (double r : returns) s.mean += r / episodes;
  for (double r : returns) s.std += (r - s.mean) * (r - s.mean) / episodes;
  s.std = std::sqrt(s.std);
  s.mean_length = steps / episodes;
  return s;
}

}  // namespace

int run_env_demo(const DemoArgs& args) {
  nlohmann::json rows = nlohmann::json::array();
  if (!args.json) {
    std::printf("%-26s %14s  %-24s %18s %8s\n", "environment", "steps/s (K=64)", "controller",
                "return (mean±std)", "length");
  }
  for (const envs::EnvInfo& info : envs::registered_envs()) {
    const EnvBenchResult bench = bench_vector_env(info.id, 64, args.bench_seconds);
    auto env = envs::make_env(info.id);
    const Controller controller = demo_controller(*env);
    const EpisodeStats s = rollouts(*env, controller, args.episodes, args.seed);
    if (!args.json) {
      std::printf("%-26s %14.0f  %-24s %10.1f ± %-6.1f %8.1f\n", info.id.c_str(),
                  bench.steps_per_second, controller.name.c_str(), s.mean, s.std, s.mean_length);
      std::fflush(stdout);
    }
    rows.push_back({{"env", info.id},
                    {"steps_per_second", bench.steps_per_second},
                    {"controller", controller.name},
                    {"return_mean", s.mean},
                    {"return_std", s.std},
                    {"episode_length", s.mean_length}});
  }
  if (args.json) std::cout << nlohmann::json{{"envs", rows}}.dump() << std::endl;
  return 0;
}

}  // namespace ddsrl::fleet
