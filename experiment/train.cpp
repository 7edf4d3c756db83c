#include "experiment/train.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <numeric>
#include <stdexcept>

#include "actor/behaviour.hpp"
#include "core/log.hpp"
#include "core/policy_file.hpp"
#include "envs/registry.hpp"
#include "evaluation/evaluate.hpp"
#include "experiment/expert.hpp"
#include "experiment/progress_line.hpp"
#include "experiment/run_folder.hpp"
#include "replay/experience_ingest.hpp"
#include "replay/table.hpp"

namespace ddsrl::experiment {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

// What the loops report between updates, for the run folder.
struct LoopState {
  double updates = 0;
  double replay_size = NAN, inserts = NAN, samples = NAN;  // transitions: the table's
};

// What every loop shares: the stopping rule, the progress line, the run folder (a row a
// second), evaluation against the target, and the summary.
class Trainer {
 public:
  Trainer(const RunConfig& c, core::Model& model, const TrainOptions& o)
      : c_(c), act_(evaluation::deterministic_policy(model)), quiet_(o.quiet),
        next_eval_(c.eval_every > 0 ? std::max(c.eval_every, c.eval_after) : -1),
        progress_(static_cast<double>(c.stop_env_steps), c.stop_seconds) {
    if (!o.run_dir.empty()) {
      folder_ = std::make_unique<RunFolder>(o.run_dir, c.path, c.resolved_yaml,
                                            o.overwrite ? RunFolder::Existing::kClear : RunFolder::Existing::kRefuse);
    }
  }

  RunFolder* folder() const { return folder_.get(); }

  // Call after each iteration; returns false when the run should stop.
  bool keep_going(const actor::Behaviour& b, const core::Metrics& metrics, const LoopState& loop) {
    const double t = seconds();
    const long env_steps = b.env_steps();
    // A row once a second, and at every percent of the step budget: a run that is over in a
    // second still draws a curve.
    const double percent = static_cast<double>(c_.stop_env_steps) / 100.0;
    if (t - last_report_ >= 1.0 || (percent > 0 && env_steps >= next_row_steps_)) {
      report(b, metrics, loop, t);
      last_report_ = t;
      next_row_steps_ = (std::floor(env_steps / percent) + 1) * percent;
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
      evaluate(b, loop);
      if (eval_.mean >= *c_.stop_target_return) {
        stop_reason_ = "target_return";
        return false;
      }
    }
    return true;
  }

  // Final evaluation (unless the target check just made it), the last row and the summary.
  json finish(const actor::Behaviour& b, const core::Metrics& metrics, const LoopState& loop) {
    const double wall = seconds();
    if (stop_reason_ != "target_return") evaluate(b, loop);
    report(b, metrics, loop, wall, true);
    json summary = {{"env", c_.env_id},
                    {"algorithm", c_.algorithm_name},
                    {"seed", c_.seed},
                    {"env_steps", b.env_steps()},
                    {"wall_seconds", wall},
                    {"steps_per_second", wall > 0 ? b.env_steps() / wall : 0.0},
                    {"episodes", b.episodes()},
                    {"updates", loop.updates},
                    {"stop_reason", stop_reason_},
                    {"eval_mean", eval_.mean},
                    {"eval_std", eval_.std},
                    {"eval_episodes", eval_.episodes},
                    {"target_return", c_.stop_target_return ? json(*c_.stop_target_return) : json()},
                    {"target_reached", c_.stop_target_return && eval_.mean >= *c_.stop_target_return}};
    if (folder_) summary["run_dir"] = folder_->dir().string();
    return summary;
  }

 private:
  double seconds() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

  void evaluate(const actor::Behaviour& b, const LoopState& loop) {
    const evaluation::ActFn& act = act_;
    eval_ = evaluation::evaluate([&act](envs::Env&) { return act; }, c_.env_id, c_.env_options, c_.eval_episodes,
                                 c_.seed + 1000);
    if (folder_) {
      folder_->append_evaluation({seconds(), static_cast<double>(b.env_steps()), loop.updates, eval_.mean, eval_.std,
                                  static_cast<double>(eval_.episodes)});
    }
  }

  // A row of the run folder and the progress line, once a second.
  void report(const actor::Behaviour& b, const core::Metrics& metrics, const LoopState& loop, double t,
              bool final_line = false) {
    const std::deque<double>& recent = b.recent_returns();
    const double mean = recent.empty() ? NAN : std::accumulate(recent.begin(), recent.end(), 0.0) / recent.size();
    const double steps = static_cast<double>(b.env_steps());
    MetricsRow row;
    row.seconds = t;
    row.env_steps = steps;
    row.steps_per_second = rates_.rate("env_steps", steps, t);
    if (std::isnan(row.steps_per_second)) row.steps_per_second = t > 0 ? steps / t : NAN;
    row.episodes = static_cast<double>(b.episodes());
    row.mean_return_100 = mean;
    row.eval_mean = eval_.episodes > 0 ? eval_.mean : NAN;
    row.policy_version = loop.updates;  // in one process every update is a new version, used at once
    row.policy_lag = 0;
    row.replay_size = loop.replay_size;
    row.inserts_per_second = rates_.rate("inserts", loop.inserts, t);
    row.samples_per_second = rates_.rate("samples", loop.samples, t);
    row.updates = loop.updates;
    row.updates_per_second = rates_.rate("updates", loop.updates, t);
    row.actors_running = 1;
    row.actor_restarts = 0;
    if (folder_) {
      core::Metrics learner = metrics;
      for (const core::Metric& m : b.metrics()) learner.push_back(m);
      folder_->append_metrics(row);
      folder_->append_learner_metrics(t, steps, loop.updates, learner);
      json counters = json::object();
      for (const core::Metric& m : learner) counters[m.name] = std::isfinite(m.value) ? json(m.value) : json();
      folder_->write_status({{"seconds", t},
                             {"env_steps", b.env_steps()},
                             {"processes", {{"train-0", {{"env_steps", b.env_steps()}, {"counters", counters}}}}}});
    }
    if (quiet_) return;
    char details[160];
    std::snprintf(details, sizeof details, "episodes %ld  return(100) %.2f  updates %.0f", b.episodes(), mean,
                  loop.updates);
    std::string extra = details;
    if (eval_.episodes > 0) {
      char e[48];
      std::snprintf(e, sizeof e, "  eval %.1f", eval_.mean);
      extra += e;
    }
    for (std::size_t i = 0; i < metrics.size() && i < 3; ++i) {
      char item[96];
      std::snprintf(item, sizeof item, "  %s %.4g", metrics[i].name.substr(metrics[i].name.find('/') + 1).c_str(),
                    metrics[i].value);
      extra += item;
    }
    progress_.show(t, steps, row.steps_per_second, extra, final_line);
  }

  const RunConfig& c_;
  evaluation::ActFn act_;
  bool quiet_;
  Clock::time_point start_ = Clock::now();
  double last_report_ = 0;
  double next_row_steps_ = 0;  // env steps of the next percent of the budget
  long next_eval_;
  std::string stop_reason_ = "env_steps";
  evaluation::EpisodeStats eval_{NAN, NAN, NAN, 0};
  ProgressLine progress_;
  Rates rates_;
  std::unique_ptr<RunFolder> folder_;
};

// Rollouts: a behaviour collecting one rollout per update.
void train_rollouts(const RunConfig& c, const learner::Problem& p, core::Model& model, actor::Behaviour& behaviour,
                    Trainer& trainer, core::Metrics& metrics, LoopState& loop) {
  std::unique_ptr<learner::RolloutLearner> learner = c.algorithm->make_rollout_learner(model, p, c.seed);
  core::ExperienceChunk chunk;
  core::Rollout rollout;
  do {
    behaviour.collect(chunk);
    const core::ChunkView view = core::view(chunk);
    core::rollout_from_chunks({&view, 1}, p.network.discrete, rollout);
    const float progress = std::max(0.0f, 1.0f - static_cast<float>(behaviour.env_steps() - rollout.size()) /
                                                     static_cast<float>(c.stop_env_steps));
    learner->learn(rollout, progress, metrics);
    ++loop.updates;
  } while (trainer.keep_going(behaviour, metrics, loop));
}

// Transitions: one vector step at a time through n-step ingest into the table, and as many
// gradient steps as the table's rate limiter allows after each.
void train_transitions(const RunConfig& c, const learner::Problem& p, core::Model& model,
                       actor::Behaviour& behaviour, Trainer& trainer, core::Metrics& metrics, LoopState& loop) {
  std::unique_ptr<learner::TransitionLearner> learner = c.algorithm->make_transition_learner(model, p, c.seed);
  const core::ReplaySpec spec = c.algorithm->replay();
  replay::Table table(table_options(c, 1));
  replay::ExperienceIngest ingest(spec.n_step, spec.gamma);
  core::ExperienceChunk chunk;
  std::vector<core::Transition> ready;
  std::vector<core::SampledItem> items;
  core::TransitionBatch batch;
  std::vector<double> priorities;
  auto learn = [&] {  // one gradient step if the rate limiter allows a whole batch
    items.clear();
    if (!table.try_sample(static_cast<std::size_t>(spec.batch_size), items)) return false;
    const float progress = static_cast<float>(behaviour.env_steps()) / static_cast<float>(c.stop_env_steps);
    core::to_batch(items, batch);
    learner->learn(batch, progress, priorities, metrics);
    if (spec.prioritized()) table.update_priorities(batch.keys, priorities);
    ++loop.updates;
    return true;
  };
  std::uint64_t chunk_number = 0;
  do {
    behaviour.collect(chunk);
    chunk.header.chunk_number = chunk_number++;
    ready.clear();
    ingest.add(core::view(chunk), ready);
    for (core::Transition& t : ready) {
      while (!table.try_move_in(t)) {
        if (!learn()) throw std::logic_error("replay rate limiter allows neither insert nor sample");
      }
    }
    while (learn()) {
    }
    loop.replay_size = static_cast<double>(table.size());
    loop.inserts = static_cast<double>(table.inserts());
    loop.samples = static_cast<double>(table.samples());
  } while (trainer.keep_going(behaviour, metrics, loop));
}

}  // namespace

json train(const RunConfig& c, const TrainOptions& options) {
  const learner::Problem p = problem(c);
  auto venv = envs::make_vector_env(c.env_id, c.envs, envs::EnvOptions::parse(c.env_id, c.env_options));
  std::unique_ptr<core::Model> model = make_model(c, p, c.seed);
  // One actor stepping every env; transitions go in one vector step at a time.
  const actor::ActorPlace place{0, 1, 1};
  const core::ActingSpec acting = c.algorithm->acting(p);
  actor::ExpertFactory expert;  // imitation: the expert labels each step
  if (acting.behaviour == "imitation") expert = expert_factory(expert_spec(c.path, c.env_id, c.env_options, acting));
  std::unique_ptr<actor::Behaviour> behaviour = actor::make_behaviour(acting, place, *venv, *model, c.seed, expert);
  Trainer trainer(c, *model, options);
  if (trainer.folder()) core::log::add_file(trainer.folder()->path("train.log"));
  core::log::info() << c.env_id << " " << c.algorithm_name << ", seed " << c.seed << ", from " << c.path
                    << (trainer.folder() ? ", run folder " + trainer.folder()->dir().string() : "");
  core::Metrics metrics;
  LoopState loop;
  if (c.algorithm->experience() == core::ExperienceKind::kRollouts) {
    train_rollouts(c, p, *model, *behaviour, trainer, metrics, loop);
  } else {
    train_transitions(c, p, *model, *behaviour, trainer, metrics, loop);
  }
  const json metadata = policy_metadata(c, behaviour->env_steps());
  if (!options.out.empty()) core::write_policy_file(options.out, metadata, *model);
  json summary = trainer.finish(*behaviour, metrics, loop);
  if (trainer.folder()) {
    core::write_policy_file(trainer.folder()->path("policy.bin"), metadata, *model);
    summary["policy"] = trainer.folder()->path("policy.bin");
    trainer.folder()->write_summary({{"summary", summary}});
    core::log::close_file();
  }
  return summary;
}

}  // namespace ddsrl::experiment
