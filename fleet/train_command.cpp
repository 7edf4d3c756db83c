#include "fleet/train_command.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <numeric>
#include <deque>
#include <functional>
#include <optional>
#include <span>

#include "actor/q_actor.hpp"
#include "actor/rollout_collector.hpp"
#include "core/checkpoint.hpp"
#include "core/config.hpp"
#include "core/policy.hpp"
#include "envs/registry.hpp"
#include "fleet/demo_controllers.hpp"
#include "fleet/episodes.hpp"
#include "fleet/policies.hpp"
#include "fleet/run_config.hpp"
#include "learner/a2c.hpp"
#include "learner/dqn.hpp"
#include "learner/ppo.hpp"
#include "learner/trpo.hpp"
#include "replay/nstep.hpp"
#include "replay/table.hpp"

namespace ddsrl::fleet {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

using EvalResult = EpisodeStats;

struct TrainArgs {
  std::string config;
  std::vector<std::string> overrides;
  std::optional<std::uint64_t> seed;
  std::string out;
  bool json = false;
};

// What every algorithm's loop shares: the stopping rule, progress lines, evaluation against
// the target, and the summary.
class Trainer {
 public:
  Trainer(const RunConfig& c, bool quiet) : c_(c), quiet_(quiet), next_eval_(c.eval_every > 0 ? c.eval_every : -1) {}

  // Call after each iteration; returns false when the run should stop.
  bool keep_going(long env_steps, long episodes, const std::deque<double>& recent, const ActFn& policy,
                  const std::string& extra) {
    const MakeAct act = [&policy](envs::Env&) { return policy; };
    const double t = seconds();
    if (!quiet_ && t - last_print_ >= 1.0) {
      const double mean = recent.empty() ? NAN : std::accumulate(recent.begin(), recent.end(), 0.0) / recent.size();
      std::fprintf(stderr, "steps %8ld  %7.0f steps/s  episodes %6ld  return(100) %8.2f  %s\n", env_steps,
                   env_steps / t, episodes, mean, extra.c_str());
      last_print_ = t;
    }
    if (env_steps >= c_.stop_env_steps) return false;
    if (c_.stop_seconds > 0 && t >= c_.stop_seconds) {
      stop_reason_ = "seconds";
      return false;
    }
    // The target is checked with the full evaluation, the same one that is reported, so a
    // run never stops on a lucky short evaluation.
    if (c_.stop_target_return && next_eval_ > 0 && env_steps >= next_eval_) {
      next_eval_ += c_.eval_every;
      eval_ = evaluate(act, c_.env_id, c_.env_options, c_.eval_episodes, c_.seed + 1000);
      if (eval_.mean >= *c_.stop_target_return) {
        stop_reason_ = "target_return";
        return false;
      }
    }
    return true;
  }

  // Final evaluation (unless the target check just made it) and the summary.
  json finish(long env_steps, long episodes, const ActFn& policy) {
    const MakeAct act = [&policy](envs::Env&) { return policy; };
    const double wall = seconds();
    if (stop_reason_ != "target_return") eval_ = evaluate(act, c_.env_id, c_.env_options, c_.eval_episodes, c_.seed + 1000);
    return {{"env", c_.env_id},
            {"algorithm", c_.algorithm},
            {"seed", c_.seed},
            {"env_steps", env_steps},
            {"wall_seconds", wall},
            {"episodes", episodes},
            {"stop_reason", stop_reason_},
            {"eval_mean", eval_.mean},
            {"eval_std", eval_.std},
            {"eval_episodes", eval_.episodes},
            {"target_return", c_.stop_target_return ? json(*c_.stop_target_return) : json()},
            {"target_reached", c_.stop_target_return && eval_.mean >= *c_.stop_target_return}};
  }

 private:
  double seconds() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

  const RunConfig& c_;
  bool quiet_;
  Clock::time_point start_ = Clock::now();
  double last_print_ = -1;
  long next_eval_;
  std::string stop_reason_ = "env_steps";
  EvalResult eval_;
};

// PPO, A2C and TRPO: an actor collecting rollouts and a learner updating on each.
json train_on_policy(RunConfig& c, const TrainArgs& args) {
  auto venv = envs::make_vector_env(c.env_id, c.envs, envs::EnvOptions::parse(c.env_id, c.env_options));
  const envs::EnvSpec& spec = venv->spec();
  c.policy.obs_dim = spec.observation_space.flat_size();
  c.policy.discrete = spec.action_space.is_discrete();
  c.policy.action_dim = c.policy.discrete ? spec.action_space.n : spec.action_space.flat_size();

  core::ActorCritic policy(c.policy, c.seed);
  actor::RolloutCollector collector(*venv, policy, c.n_steps, c.seed);
  if (c.normalize_reward) {
    collector.scale_rewards(c.algorithm == "a2c" ? c.a2c.gamma : c.algorithm == "trpo" ? c.trpo.gamma : c.ppo.gamma);
  }
  std::unique_ptr<learner::Ppo> ppo;
  std::unique_ptr<learner::A2c> a2c;
  std::unique_ptr<learner::Trpo> trpo;
  if (c.algorithm == "a2c") {
    a2c = std::make_unique<learner::A2c>(policy, c.a2c);
  } else if (c.algorithm == "trpo") {
    trpo = std::make_unique<learner::Trpo>(policy, c.trpo, c.seed + 1);
  } else {
    ppo = std::make_unique<learner::Ppo>(policy, c.ppo, c.seed + 1);
  }
  core::Rollout rollout;
  Trainer trainer(c, args.json);
  const ActFn act = greedy(policy);
  char extra[96] = "";
  do {
    collector.collect(rollout);
    const float progress = std::max(0.0f, 1.0f - static_cast<float>(collector.env_steps() - rollout.size()) /
                                                     static_cast<float>(c.stop_env_steps));
    if (ppo) {
      const learner::PpoStats stats = ppo->update(rollout, progress);
      std::snprintf(extra, sizeof extra, "entropy %.3f  kl %.4f", stats.entropy, stats.approx_kl);
    } else if (a2c) {
      const learner::A2cStats stats = a2c->update(rollout, progress);
      std::snprintf(extra, sizeof extra, "entropy %.3f  value loss %.4f", stats.entropy, stats.value_loss);
    } else {
      const learner::TrpoStats stats = trpo->update(rollout);
      std::snprintf(extra, sizeof extra, "kl %.4f  gain %.4f  shrinks %d", stats.kl, stats.surrogate_gain,
                    stats.line_search_steps);
    }
  } while (trainer.keep_going(collector.env_steps(), collector.episodes(), collector.recent_returns(), act, extra));
  if (!args.out.empty()) {
    write_policy(args.out, policy_metadata(c, collector.env_steps()), [&](std::ostream& o) { policy.save(o); });
  }
  return trainer.finish(collector.env_steps(), collector.episodes(), act);
}

json train_dqn(RunConfig& c, const TrainArgs& args) {
  auto venv = envs::make_vector_env(c.env_id, c.envs, envs::EnvOptions::parse(c.env_id, c.env_options));
  const envs::EnvSpec& spec = venv->spec();
  if (!spec.action_space.is_discrete()) {
    throw core::ConfigError(args.config + ": algorithm dqn needs a discrete action space; " + c.env_id + " has " +
                            spec.action_space.describe());
  }
  core::nn::Mlp<float> q(q_network_spec(c, spec.observation_space.flat_size(), spec.action_space.n));
  learner::Dqn::init_network(q, c.output_gain, c.seed);
  replay::Table table(dqn_table_options(c, args.config, 1));
  learner::Dqn dqn(q, c.dqn);
  actor::QActor actor(*venv, q, c.dqn.dueling, c.seed);
  std::vector<float> obs_scale, obs_offset;
  obs_box_transform(c, spec.observation_space, args.config, obs_scale, obs_offset);
  if (!obs_scale.empty()) actor.set_obs_transform(obs_scale, obs_offset);
  std::vector<replay::NStepBuilder> streams(static_cast<std::size_t>(c.envs), replay::NStepBuilder(c.n_step, c.dqn.gamma));

  Trainer trainer(c, args.json);
  const ActFn act = greedy(q, c.dqn.dueling, obs_scale, obs_offset);
  std::vector<core::EnvStep> steps;
  std::vector<core::Transition> ready;
  std::vector<core::SampledItem> batch;
  std::vector<core::Key> keys;
  std::vector<double> priorities;
  learner::DqnStats stats;
  const double explore_steps = std::max(1.0, static_cast<double>(c.epsilon_fraction) * c.stop_env_steps);
  auto learn = [&] {  // one gradient step if the rate limiter allows a whole batch
    batch.clear();
    if (!table.try_sample(static_cast<std::size_t>(c.dqn.batch_size), batch)) return false;
    const float progress = static_cast<float>(actor.env_steps()) / static_cast<float>(c.stop_env_steps);
    stats = dqn.update(batch, progress, keys, priorities);
    if (c.sampler == "prioritized") table.update_priorities(keys, priorities);
    return true;
  };
  char extra[96] = "";
  do {
    const double frac = std::min(1.0, static_cast<double>(actor.env_steps()) / explore_steps);
    const float epsilon = static_cast<float>(c.epsilon_start + frac * (c.epsilon_end - c.epsilon_start));
    actor.step(epsilon, steps);
    ready.clear();
    for (const core::EnvStep& s : steps) {
      streams[s.stream].push(s.obs, std::span<const float>(&s.action, 1), s.reward, s.next_obs, s.terminated,
                             s.truncated, ready);
    }
    for (core::Transition& t : ready) {
      while (!table.try_move_in(t)) {
        if (!learn()) throw std::logic_error("replay rate limiter allows neither insert nor sample");
      }
    }
    while (learn()) {
    }
    std::snprintf(extra, sizeof extra, "epsilon %.3f  loss %.4f  q %.2f  updates %ld", epsilon, stats.loss,
                  stats.mean_q, stats.updates);
  } while (trainer.keep_going(actor.env_steps(), actor.episodes(), actor.recent_returns(), act, extra));
  if (!args.out.empty()) {
    json meta = policy_metadata(c, actor.env_steps());
    meta["obs_scale"] = obs_scale;
    meta["obs_offset"] = obs_offset;
    write_policy(args.out, meta, [&](std::ostream& o) { q.save(o); });
  }
  return trainer.finish(actor.env_steps(), actor.episodes(), act);
}

int run_train(const TrainArgs& args) {
  RunConfig c = read_config(args.config, args.overrides);
  if (args.seed) c.seed = *args.seed;
  const json summary = c.algorithm == "dqn" ? train_dqn(c, args) : train_on_policy(c, args);
  if (args.json) {
    std::cout << summary.dump() << std::endl;
  } else {
    std::printf("%s %s: %ld env steps in %.1f s; deterministic evaluation %.1f ± %.1f over %d episodes\n",
                c.env_id.c_str(), c.algorithm.c_str(), summary["env_steps"].get<long>(),
                summary["wall_seconds"].get<double>(), summary["eval_mean"].get<double>(),
                summary["eval_std"].get<double>(), summary["eval_episodes"].get<int>());
  }
  return 0;
}

struct EvalArgs {
  std::string checkpoint;
  std::string controller;                // instead of a checkpoint: zero | lqr | demo
  std::string env;                       // with --controller
  std::vector<std::string> env_options;  // with --controller
  int episodes = 20;
  std::uint64_t seed = 0;
  bool json = false;
};

// A classical controller instead of a learned policy: zero action, LQR (ReactionDiffusion-v0
// and CartDoublePole-v0, full-state, see envs/lqr.hpp) or the demo's controller.
int run_controller_eval(const EvalArgs& args) {
  if (args.env.empty()) throw std::runtime_error("--controller needs --env");
  const MakeAct make = [&args](envs::Env& env) -> ActFn {
    if (args.controller == "zero") {
      const std::size_t dim = static_cast<std::size_t>(env.spec().action_space.flat_size());
      return [dim](std::span<const float>, std::int64_t& d, std::vector<float>& c) {
        d = 0;
        c.assign(dim, 0.0f);
      };
    }
    const Controller controller = demo_controller(env);
    if (args.controller == "lqr" && controller.name.rfind("LQR", 0) != 0) {
      throw std::runtime_error("--controller lqr: no LQR controller for " + env.spec().id +
                               " (ReactionDiffusion-v0 and CartDoublePole-v0 have one)");
    }
    return controller.act;
  };
  const EvalResult r = evaluate(make, args.env, args.env_options, args.episodes, args.seed + 2000);
  if (args.json) {
    std::cout << json{{"env", args.env}, {"controller", args.controller}, {"eval_mean", r.mean}, {"eval_std", r.std},
                      {"eval_episodes", r.episodes}}.dump()
              << std::endl;
  } else {
    std::printf("%s: %s controller %.2f ± %.2f over %d episodes\n", args.env.c_str(), args.controller.c_str(), r.mean,
                r.std, r.episodes);
  }
  return 0;
}

int run_eval(const EvalArgs& args) {
  if (!args.controller.empty()) return run_controller_eval(args);
  if (args.checkpoint.empty()) throw std::runtime_error("ddsrl eval needs a policy file or --controller");
  std::ifstream file(args.checkpoint, std::ios::binary);
  if (!file) throw std::runtime_error(args.checkpoint + ": cannot be read");
  json meta;
  std::unique_ptr<core::ActorCritic> policy;
  std::unique_ptr<core::nn::Mlp<float>> q;
  try {
    meta = json::parse(core::read_checkpoint_header(file));
    if (meta.at("algorithm") == "dqn") {
      q = std::make_unique<core::nn::Mlp<float>>(core::nn::Mlp<float>::load(file));
    } else {
      policy = std::make_unique<core::ActorCritic>(core::ActorCritic::load(file));
    }
  } catch (const std::exception& e) {
    throw std::runtime_error(args.checkpoint + ": " + e.what());
  }
  const std::string env_id = meta.at("env").get<std::string>();
  const auto options = meta.at("env_options").get<std::vector<std::string>>();
  const ActFn act = q ? greedy(*q, meta.value("dueling", false), meta.value("obs_scale", std::vector<float>{}),
                               meta.value("obs_offset", std::vector<float>{}))
                      : greedy(*policy);
  const EvalResult r = evaluate([&act](envs::Env&) { return act; }, env_id, options, args.episodes, args.seed + 2000);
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
  eval->add_option("checkpoint", eval_args->checkpoint, "policy file from ddsrl train --out");
  eval->add_option("--controller", eval_args->controller, "evaluate a classical controller instead")
      ->check(CLI::IsMember({"zero", "lqr", "demo"}));
  eval->add_option("--env", eval_args->env, "environment, with --controller");
  eval->add_option("--set", eval_args->env_options, "environment option key=value, with --controller");
  eval->add_option("--episodes", eval_args->episodes, "episodes")->capture_default_str()->check(CLI::Range(1, 1000000));
  eval->add_option("--seed", eval_args->seed, "seed of the evaluation episodes")->capture_default_str();
  eval->add_flag("--json", eval_args->json, "print one JSON object last");
  eval->callback([eval_args, &exit_code] { exit_code = run_eval(*eval_args); });
}

}  // namespace ddsrl::fleet
