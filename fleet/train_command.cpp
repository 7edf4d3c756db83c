#include "fleet/train_command.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <numeric>
#include <optional>

#include "actor/rollout_collector.hpp"
#include "core/config.hpp"
#include "core/policy.hpp"
#include "envs/registry.hpp"
#include "learner/ppo.hpp"

namespace ddsrl::fleet {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

struct RunConfig {
  std::string env_id;
  std::vector<std::string> env_options;  // key=value
  std::string algorithm;
  std::uint64_t seed = 1;
  int envs = 8;
  long stop_env_steps = 100000;
  std::optional<double> stop_target_return;
  double stop_seconds = 0;
  int eval_episodes = 20;
  long eval_every = 0;
  core::PolicySpec policy;
  int n_steps = 32;
  learner::PpoConfig ppo;
};

// Reads and validates the whole config; every error names file, key and line.
RunConfig read_config(const std::string& path, const std::vector<std::string>& overrides) {
  core::ConfigNode root = core::ConfigNode::load_file(path);
  root.apply_overrides(overrides);
  RunConfig c;
  c.env_id = root.required_text("env");
  for (const auto& [k, v] : root.string_map("env_options")) c.env_options.push_back(k + "=" + v);
  c.algorithm = root.choice("algorithm", "ppo", {"ppo"});
  c.seed = static_cast<std::uint64_t>(root.integer("seed", 1, 0, 1L << 62));
  c.envs = static_cast<int>(root.integer("envs", 8, 1, 4096));

  core::ConfigNode& stop = root.child("stop");
  c.stop_env_steps = stop.integer("env_steps", 100000, 1, 1L << 40);
  if (stop.has("target_return")) c.stop_target_return = stop.number("target_return", 0, -1e12, 1e12);
  c.stop_seconds = stop.number("seconds", 0, 0, 1e7);

  core::ConfigNode& eval = root.child("eval");
  c.eval_episodes = static_cast<int>(eval.integer("episodes", 20, 1, 100000));
  c.eval_every = eval.integer("every", c.stop_target_return ? 10000 : 0, 0, 1L << 40);

  core::ConfigNode& policy = root.child("policy");
  for (long h : policy.integers("hidden", {64, 64}, 1, 1 << 16)) c.policy.hidden.push_back(static_cast<int>(h));
  c.policy.activation = core::nn::activation_from_string(policy.choice("activation", "tanh", {"tanh", "relu"}));
  c.policy.init_log_std = static_cast<float>(policy.number("init_log_std", 0.0, -20, 5));

  core::ConfigNode& p = root.child("ppo");
  learner::PpoConfig& o = c.ppo;
  c.n_steps = static_cast<int>(p.integer("n_steps", 32, 1, 1 << 20));
  o.gamma = static_cast<float>(p.number("gamma", o.gamma, 0, 1));
  o.gae_lambda = static_cast<float>(p.number("gae_lambda", o.gae_lambda, 0, 1));
  o.epochs = static_cast<int>(p.integer("epochs", o.epochs, 1, 10000));
  o.minibatch_size = static_cast<int>(p.integer("minibatch_size", o.minibatch_size, 1, 1 << 24));
  o.clip_range = static_cast<float>(p.number("clip_range", o.clip_range, 0, 10));
  o.anneal_clip = p.flag("anneal_clip", o.anneal_clip);
  o.clip_value = p.flag("clip_value", o.clip_value);
  o.ent_coef = static_cast<float>(p.number("ent_coef", o.ent_coef, 0, 10));
  o.vf_coef = static_cast<float>(p.number("vf_coef", o.vf_coef, 0, 100));
  o.max_grad_norm = static_cast<float>(p.number("max_grad_norm", o.max_grad_norm, 1e-9, 1e9));
  o.learning_rate = static_cast<float>(p.number("learning_rate", o.learning_rate, 1e-12, 10));
  o.anneal_lr = p.flag("anneal_lr", o.anneal_lr);
  o.normalize_advantage = p.flag("normalize_advantage", o.normalize_advantage);
  o.target_kl = static_cast<float>(p.number("target_kl", o.target_kl, -1, 100));
  o.adam_eps = static_cast<float>(p.number("adam_eps", o.adam_eps, 1e-12, 1));
  root.expect_all_used();
  return c;
}

struct EvalResult {
  double mean = 0, std = 0;
  int episodes = 0;
};

// The deterministic policy (the mode of the action distribution) on fresh seeds.
EvalResult evaluate(core::ActorCritic& policy, const std::string& env_id, const std::vector<std::string>& options,
                    int episodes, std::uint64_t seed) {
  auto env = envs::make_env(env_id, envs::EnvOptions::parse(env_id, options));
  const int d = env->spec().observation_space.flat_size();
  std::vector<float> obs(d), action;
  std::vector<int> discrete;
  Eigen::MatrixXf continuous;
  Eigen::VectorXf log_prob, value;
  std::mt19937_64 rng(seed);
  std::vector<double> returns;
  for (int e = 0; e < episodes; ++e) {
    env->reset(1'000'003ULL * (seed + 1) + static_cast<std::uint64_t>(e), obs);
    double total = 0;
    for (;;) {
      policy.act(Eigen::Map<const Eigen::MatrixXf>(obs.data(), d, 1), rng, true, discrete, continuous, log_prob, value);
      envs::StepResult r;
      if (env->spec().action_space.is_discrete()) {
        r = env->step(envs::Action::discrete(discrete[0]), obs);
      } else {
        action.assign(continuous.data(), continuous.data() + continuous.size());
        r = env->step(envs::Action::continuous(action), obs);
      }
      total += r.reward;
      if (r.terminated || r.truncated) break;
    }
    returns.push_back(total);
  }
  EvalResult out;
  out.episodes = episodes;
  out.mean = std::accumulate(returns.begin(), returns.end(), 0.0) / episodes;
  for (double r : returns) out.std += (r - out.mean) * (r - out.mean) / episodes;
  out.std = std::sqrt(out.std);
  return out;
}

struct TrainArgs {
  std::string config;
  std::vector<std::string> overrides;
  std::optional<std::uint64_t> seed;
  std::string out;
  bool json = false;
};

int run_train(const TrainArgs& args) {
  RunConfig c = read_config(args.config, args.overrides);
  if (args.seed) c.seed = *args.seed;
  auto venv = envs::make_vector_env(c.env_id, c.envs, envs::EnvOptions::parse(c.env_id, c.env_options));
  const envs::EnvSpec& spec = venv->spec();
  c.policy.obs_dim = spec.observation_space.flat_size();
  c.policy.discrete = spec.action_space.is_discrete();
  c.policy.action_dim = c.policy.discrete ? spec.action_space.n : spec.action_space.flat_size();
  c.policy.action_low = spec.action_space.low;
  c.policy.action_high = spec.action_space.high;

  core::ActorCritic policy(c.policy, c.seed);
  actor::RolloutCollector collector(*venv, policy, c.n_steps, c.seed);
  learner::Ppo ppo(policy, c.ppo, c.seed + 1);
  core::Rollout rollout;

  const auto start = Clock::now();
  auto seconds = [&] { return std::chrono::duration<double>(Clock::now() - start).count(); };
  double last_print = -1;
  long next_eval = c.eval_every > 0 ? c.eval_every : -1;
  bool target_reached = false;
  std::string stop_reason = "env_steps";
  EvalResult final_eval;
  while (collector.env_steps() < c.stop_env_steps) {
    collector.collect(rollout);
    const float progress = 1.0f - static_cast<float>(collector.env_steps() - rollout.size()) /
                                      static_cast<float>(c.stop_env_steps);
    const learner::PpoStats stats = ppo.update(rollout, std::max(progress, 0.0f));
    const double t = seconds();
    if (!args.json && t - last_print >= 1.0) {
      const auto& recent = collector.recent_returns();
      const double mean = recent.empty() ? NAN : std::accumulate(recent.begin(), recent.end(), 0.0) / recent.size();
      std::fprintf(stderr, "steps %8ld  %7.0f steps/s  episodes %6ld  return(100) %8.2f  entropy %.3f  kl %.4f\n",
                   collector.env_steps(), collector.env_steps() / t, collector.episodes(), mean, stats.entropy,
                   stats.approx_kl);
      last_print = t;
    }
    if (c.stop_seconds > 0 && t >= c.stop_seconds) {
      stop_reason = "seconds";
      break;
    }
    // The target is checked with the full evaluation, the same one that is reported, so a
    // run never stops on a lucky short evaluation.
    if (c.stop_target_return && next_eval > 0 && collector.env_steps() >= next_eval) {
      next_eval += c.eval_every;
      final_eval = evaluate(policy, c.env_id, c.env_options, c.eval_episodes, c.seed + 1000);
      if (final_eval.mean >= *c.stop_target_return) {
        stop_reason = "target_return";
        break;
      }
    }
  }
  const double wall = seconds();
  if (stop_reason != "target_return") {
    final_eval = evaluate(policy, c.env_id, c.env_options, c.eval_episodes, c.seed + 1000);
  }
  target_reached = c.stop_target_return && final_eval.mean >= *c.stop_target_return;

  if (!args.out.empty()) {
    std::ofstream file(args.out, std::ios::binary);
    const json meta = {{"env", c.env_id}, {"env_options", c.env_options}, {"algorithm", c.algorithm},
                       {"env_steps", collector.env_steps()}};
    policy.save(file, meta.dump());
    if (!file) throw std::runtime_error(args.out + ": could not write the policy");
  }
  const json summary = {{"env", c.env_id},
                        {"algorithm", c.algorithm},
                        {"seed", c.seed},
                        {"env_steps", collector.env_steps()},
                        {"wall_seconds", wall},
                        {"episodes", collector.episodes()},
                        {"stop_reason", stop_reason},
                        {"eval_mean", final_eval.mean},
                        {"eval_std", final_eval.std},
                        {"eval_episodes", final_eval.episodes},
                        {"target_return", c.stop_target_return ? json(*c.stop_target_return) : json()},
                        {"target_reached", target_reached}};
  if (args.json) {
    std::cout << summary.dump() << std::endl;
  } else {
    std::printf("%s %s: %ld env steps in %.1f s; deterministic evaluation %.1f ± %.1f over %d episodes\n",
                c.env_id.c_str(), c.algorithm.c_str(), collector.env_steps(), wall, final_eval.mean,
                final_eval.std, final_eval.episodes);
  }
  return 0;
}

struct EvalArgs {
  std::string checkpoint;
  int episodes = 20;
  std::uint64_t seed = 0;
  bool json = false;
};

int run_eval(const EvalArgs& args) {
  std::ifstream file(args.checkpoint, std::ios::binary);
  if (!file) throw std::runtime_error(args.checkpoint + ": cannot be read");
  std::string meta_text;
  core::ActorCritic policy = [&] {
    try {
      return core::ActorCritic::load(file, meta_text);
    } catch (const std::exception& e) {
      throw std::runtime_error(args.checkpoint + ": " + e.what());
    }
  }();
  const json meta = json::parse(meta_text);
  const std::string env_id = meta.at("env").get<std::string>();
  const auto options = meta.at("env_options").get<std::vector<std::string>>();
  const EvalResult r = evaluate(policy, env_id, options, args.episodes, args.seed + 2000);
  if (args.json) {
    std::cout << json{{"env", env_id}, {"eval_mean", r.mean}, {"eval_std", r.std}, {"eval_episodes", r.episodes}}.dump()
              << std::endl;
  } else {
    std::printf("%s: deterministic policy %.1f ± %.1f over %d episodes\n", env_id.c_str(), r.mean, r.std, r.episodes);
  }
  return 0;
}

}  // namespace

void add_train_commands(CLI::App& app, int& exit_code) {
  auto train_args = std::make_shared<TrainArgs>();
  CLI::App* train = app.add_subcommand("train", "train in one process (no DDS) from a YAML config");
  train->add_option("config", train_args->config, "experiment config (YAML)")->required()->check(CLI::ExistingFile);
  train->add_option("--set", train_args->overrides, "override a config key: dotted.key=value (repeatable)");
  train->add_option("--seed", train_args->seed, "override the config's seed");
  train->add_option("--out", train_args->out, "write the final policy to this file");
  train->add_flag("--json", train_args->json, "print one JSON summary object last");
  train->callback([train_args, &exit_code] { exit_code = run_train(*train_args); });

  auto eval_args = std::make_shared<EvalArgs>();
  CLI::App* eval = app.add_subcommand("eval", "evaluate a saved policy deterministically on fresh seeds");
  eval->add_option("checkpoint", eval_args->checkpoint, "policy file from ddsrl train --out")->required();
  eval->add_option("--episodes", eval_args->episodes, "episodes")->capture_default_str()->check(CLI::Range(1, 1000000));
  eval->add_option("--seed", eval_args->seed, "seed of the evaluation episodes")->capture_default_str();
  eval->add_flag("--json", eval_args->json, "print one JSON object last");
  eval->callback([eval_args, &exit_code] { exit_code = run_eval(*eval_args); });
}

}  // namespace ddsrl::fleet
