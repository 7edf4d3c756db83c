#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>

#include "cli/commands.hpp"
#include "core/log.hpp"
#include "core/policy_file.hpp"
#include "evaluation/controllers.hpp"
#include "evaluation/evaluate.hpp"
#include "experiment/run_config.hpp"
#include "experiment/imitate.hpp"
#include "experiment/imitation_config.hpp"
#include "experiment/run_folder.hpp"
#include "experiment/train.hpp"

namespace ddsrl::cli {
namespace {

using nlohmann::json;

struct TrainArgs {
  std::string config;
  std::vector<std::string> overrides;
  std::optional<std::uint64_t> seed;
  std::string out;
  std::string run_dir;
  bool overwrite = false;
  bool json = false;
};

int run_train(const TrainArgs& args) {
  // --seed as an override, so that the run folder's config.yaml says the seed the run used.
  std::vector<std::string> overrides = args.overrides;
  if (args.seed) overrides.push_back("seed=" + std::to_string(*args.seed));
  experiment::RunConfig c = experiment::read_config(args.config, overrides);
  core::log::set_source("train");
  const std::string run_dir =
      !args.run_dir.empty() ? args.run_dir : "runs/" + experiment::default_run_name(args.config);
  const json summary = experiment::train(c, {args.out, args.json, run_dir, args.overwrite});
  if (args.json) {
    std::cout << summary.dump() << std::endl;
  } else {
    const double mean = summary["eval_mean"].is_number() ? summary["eval_mean"].get<double>() : NAN;
    char evaluation[96] = "not evaluated";
    if (std::isfinite(mean)) {
      std::snprintf(evaluation, sizeof evaluation, "%.1f ± %.1f over %d episodes", mean,
                    summary["eval_std"].get<double>(), summary["eval_episodes"].get<int>());
    }
    std::printf("%s %s: %ld env steps in %.1f s; deterministic evaluation %s; run folder %s\n", c.env_id.c_str(),
                c.algorithm_name.c_str(), summary["env_steps"].get<long>(), summary["wall_seconds"].get<double>(),
                evaluation, summary.value("run_dir", std::string("-")).c_str());
  }
  return 0;
}

int run_imitate(const TrainArgs& args) {
  experiment::ImitationConfig c = experiment::read_imitation_config(args.config, args.overrides);
  if (args.seed) c.seed = *args.seed;
  const json summary = experiment::imitate(c, {args.out, args.json});
  if (args.json) {
    std::cout << summary.dump() << std::endl;
  } else {
    std::printf("%s %s from %s: %ld labels in %.1f s; deterministic evaluation %.1f ± %.1f over %d episodes\n",
                c.env_id.c_str(), c.method.c_str(), c.expert.c_str(), summary["labels"].get<long>(),
                summary["wall_seconds"].get<double>(), summary["eval_mean"].get<double>(),
                summary["eval_std"].get<double>(), summary["eval_episodes"].get<int>());
    if (summary.contains("expert_eval_mean")) {
      std::printf("expert %.1f ± %.1f on the same episodes\n", summary["expert_eval_mean"].get<double>(),
                  summary["expert_eval_std"].get<double>());
    }
  }
  return 0;
}

struct EvalArgs {
  std::string checkpoint;
  std::string controller;                // instead of a checkpoint: zero | lqr | demo | ilqr | mpc | dp
  std::string env;                       // with --controller
  std::vector<std::string> env_options;  // with --controller
  int horizon = 0;                       // ilqr, mpc: steps planned (0: the controller's default)
  int episodes = 20;
  std::uint64_t seed = 0;
  bool json = false;
};

void print_evaluation(const EvalArgs& args, const std::string& env, const evaluation::EpisodeStats& r,
                      const std::vector<double>& step_ms = {}) {
  double median_ms = 0, max_ms = 0, mean_ms = 0;
  if (!step_ms.empty()) {
    std::vector<double> sorted = step_ms;
    std::sort(sorted.begin(), sorted.end());
    median_ms = sorted[sorted.size() / 2];
    max_ms = sorted.back();
    for (double ms : sorted) mean_ms += ms / static_cast<double>(sorted.size());
  }
  if (args.json) {
    json j = {{"env", env},           {"eval_mean", r.mean}, {"eval_std", r.std}, {"eval_min", r.min},
              {"eval_max", r.max},     {"eval_episodes", r.episodes}, {"mean_length", r.mean_length}};
    if (!args.controller.empty()) {
      j["controller"] = args.controller;
      j["env_options"] = args.env_options;
      j["ms_per_step_median"] = median_ms;
      j["ms_per_step_mean"] = mean_ms;  // with a plan made once per episode, the median misses it
      j["ms_per_step_max"] = max_ms;
      if (args.horizon > 0) j["horizon"] = args.horizon;
    }
    std::cout << j.dump() << std::endl;
  } else if (!args.controller.empty()) {
    std::printf("%s: %s controller %.2f ± %.2f over %d episodes; ms per control step: median %.3f, mean %.3f, max %.1f\n",
                env.c_str(), args.controller.c_str(), r.mean, r.std, r.episodes, median_ms, mean_ms, max_ms);
  } else {
    std::printf("%s: deterministic policy %.1f ± %.1f over %d episodes\n", env.c_str(), r.mean, r.std, r.episodes);
  }
}

// A reference controller instead of a learned policy (evaluation/controllers.hpp), each control
// step timed.
int run_controller_eval(const EvalArgs& args) {
  if (args.env.empty()) throw CLI::ValidationError("--controller", "needs --env");
  auto step_ms = std::make_shared<std::vector<double>>();
  const evaluation::MakeAct make = [&args, step_ms](envs::Env& env) -> evaluation::ActFn {
    const evaluation::Controller controller =
        evaluation::make_controller(args.controller, env, {args.env, args.env_options, args.horizon});
    return [act = controller.act, step_ms](std::span<const float> obs, std::int64_t& d, std::vector<float>& c) {
      const auto start = std::chrono::steady_clock::now();
      act(obs, d, c);
      step_ms->push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    };
  };
  const evaluation::EpisodeStats r = evaluation::evaluate(make, args.env, args.env_options, args.episodes, args.seed + 2000);
  print_evaluation(args, args.env, r, *step_ms);
  return 0;
}

int run_eval(const EvalArgs& args) {
  // Options that would be ignored are refused: a run that silently did something else than
  // asked is worse than an error. These are usage errors (exit 64), as CLI11's own are.
  if (!args.controller.empty() && !args.checkpoint.empty()) {
    throw CLI::ValidationError("--controller", "ddsrl eval takes a policy file or --controller, not both");
  }
  if (args.horizon > 0 && args.controller != "ilqr" && args.controller != "mpc") {
    throw CLI::ValidationError("--horizon", "is for --controller ilqr or mpc (dp plans the whole episode)");
  }
  if (args.controller.empty() && (!args.env.empty() || !args.env_options.empty())) {
    throw CLI::ValidationError("--env/--set", "go with --controller: a policy file names its environment and options");
  }
  if (!args.controller.empty()) return run_controller_eval(args);
  if (args.checkpoint.empty()) throw CLI::ValidationError("policy", "ddsrl eval needs a policy file or --controller");
  core::PolicyFile file = core::read_policy_file(args.checkpoint);
  std::string env_id;
  std::vector<std::string> options;
  try {
    env_id = file.metadata.at("env").get<std::string>();
    options = file.metadata.at("env_options").get<std::vector<std::string>>();
  } catch (const json::exception& e) {
    throw std::runtime_error(args.checkpoint + ": metadata: " + e.what());
  }
  core::Model& model = *file.model;
  const evaluation::EpisodeStats r = evaluation::evaluate(
      [&model](envs::Env&) { return evaluation::deterministic_policy(model); }, env_id, options, args.episodes,
      args.seed + 2000);
  print_evaluation(args, env_id, r);
  return 0;
}

}  // namespace

void add_train_commands(CLI::App& app, int& exit_code) {
  auto train_args = std::make_shared<TrainArgs>();
  CLI::App* train = app.add_subcommand("train", "train in one process (no DDS) from a YAML config");
  train->add_option("config", train_args->config, "experiment config (YAML) or preset name")->required()->transform(config_file());
  train->add_option("--set", train_args->overrides, "override a config key: dotted.key=value (repeatable)");
  train->add_option("--seed", train_args->seed, "override the config's seed");
  train->add_option("--out", train_args->out, "write the final policy to this file too");
  train->add_option("--run-dir", train_args->run_dir, "run folder, as ddsrl launch writes it (default: runs/RUN)");
  train->add_flag("--overwrite", train_args->overwrite, "replace the run the run folder holds (otherwise refused)");
  train->add_flag("--json", train_args->json, "print one JSON summary object last");
  train->callback([train_args, &exit_code] { exit_code = run_train(*train_args); });

  auto imitate_args = std::make_shared<TrainArgs>();
  CLI::App* imitate = app.add_subcommand("imitate", "imitation learning (bc, dagger, dart) from an expert, in one process");
  imitate->add_option("config", imitate_args->config, "imitation config (YAML) or preset name")
      ->required()
      ->transform(config_file());
  imitate->add_option("--set", imitate_args->overrides, "override a config key: dotted.key=value (repeatable)");
  imitate->add_option("--seed", imitate_args->seed, "override the config's seed");
  imitate->add_option("--out", imitate_args->out, "write the final policy to this file");
  imitate->add_flag("--json", imitate_args->json, "print one JSON summary object last (no progress lines)");
  imitate->callback([imitate_args, &exit_code] { exit_code = run_imitate(*imitate_args); });

  auto eval_args = std::make_shared<EvalArgs>();
  CLI::App* eval = app.add_subcommand("eval", "evaluate a saved policy deterministically on fresh seeds");
  eval->add_option("checkpoint", eval_args->checkpoint, "policy file from ddsrl train --out");
  eval->add_option("--controller", eval_args->controller, "evaluate a reference controller instead")
      ->check(CLI::IsMember(evaluation::controller_names()));
  eval->add_option("--env", eval_args->env, "environment, with --controller");
  eval->add_option("--set", eval_args->env_options, "environment option key=value, with --controller");
  eval->add_option("--horizon", eval_args->horizon, "ilqr, mpc: steps planned (default: the controller's)")
      ->check(CLI::Range(1, 1000000));
  eval->add_option("--episodes", eval_args->episodes, "episodes")->capture_default_str()->check(CLI::Range(1, 1000000));
  eval->add_option("--seed", eval_args->seed, "seed of the evaluation episodes")->capture_default_str();
  eval->add_flag("--json", eval_args->json, "print one JSON object last");
  eval->callback([eval_args, &exit_code] { exit_code = run_eval(*eval_args); });
}

}  // namespace ddsrl::cli
