#include "experiment/imitate.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>

#include "core/config.hpp"
#include "core/policy_file.hpp"
#include "envs/registry.hpp"
#include "evaluation/controllers.hpp"
#include "experiment/expert.hpp"
#include "evaluation/evaluate.hpp"
#include "learner/imitation.hpp"

namespace ddsrl::experiment {
namespace {

using nlohmann::json;

// The expert for `env` (an instance of the config's environment it may read the state of).
evaluation::ActFn make_expert(const ImitationConfig& c, envs::Env& env) {
  ExpertSpec spec;
  spec.config_path = c.path;
  spec.env_id = c.env_id;
  spec.env_options = c.env_options;
  spec.expert = c.expert;
  spec.horizon = c.expert_horizon;
  spec.warm_start = c.expert_warm_start;
  return experiment::make_expert(spec, env);
}

// Collects, labels, fits and evaluates, round by round.
class Imitation {
 public:
  Imitation(const ImitationConfig& c, bool quiet)
      : c_(c),
        quiet_(quiet),
        env_(envs::make_env(c.env_id, envs::EnvOptions::parse(c.env_id, c.env_options))),
        space_(env_->spec().action_space),
        policy_(spec(c, *env_), c.seed),
        learner_(policy_, c.learner, c.seed + 1),
        learner_act_(evaluation::deterministic_policy(policy_)),
        expert_act_(make_expert(c, *env_)),
        rng_(c.seed + 2),
        obs_(static_cast<std::size_t>(env_->spec().observation_space.flat_size())) {
    noise_.setConstant(space_.is_discrete() ? 1 : space_.flat_size(), c.noise);
  }

  json run() {
    const auto start = std::chrono::steady_clock::now();
    json rounds = json::array();
    long labels = 0;
    evaluation::EpisodeStats last;
    for (int round = 0; round < c_.rounds; ++round) {
      const long n = c_.labels / c_.rounds + (round + 1 == c_.rounds ? c_.labels % c_.rounds : 0);
      const json noise_used = noise_json();
      collect(round, n);
      if (c_.method == "dart" && c_.adapt_noise) adapt_noise();
      learner_.add(round_obs_, round_labels_);
      core::Metrics metrics;
      learner_.fit(metrics);
      labels += n;
      last = evaluate_learner();
      const double loss = metrics.empty() ? NAN : metrics[0].value;
      rounds.push_back({{"labels", labels}, {"eval_mean", last.mean}, {"eval_std", last.std}, {"loss", loss},
                        {"noise", noise_used}});
      if (!quiet_) {
        std::fprintf(stderr, "round %3d  labels %8ld  loss %10.5g  eval %9.2f ± %.2f\n", round, labels, loss,
                     last.mean, last.std);
      }
    }
    json summary = {{"env", c_.env_id},
                    {"env_options", c_.env_options},
                    {"method", c_.method},
                    {"expert", c_.expert},
                    {"seed", c_.seed},
                    {"labels", labels},
                    {"rounds", rounds},
                    {"eval_mean", last.mean},
                    {"eval_std", last.std},
                    {"eval_episodes", last.episodes},
                    {"wall_seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()}};
    if (c_.eval_expert) {
      const ImitationConfig& c = c_;
      const evaluation::EpisodeStats e = evaluation::evaluate(
          [&c](envs::Env& env) { return make_expert(c, env); }, c.env_id, c.env_options, c.eval_episodes, c.seed + 1000);
      summary["expert_eval_mean"] = e.mean;
      summary["expert_eval_std"] = e.std;
      // The zero action on the same seeds: the score 0 of the normalized score (R - R_zero) /
      // (R_expert - R_zero), which says "95% of the expert" for negative returns too.
      const evaluation::EpisodeStats z = evaluation::evaluate(
          [&c](envs::Env& env) { return evaluation::make_controller("zero", env, {c.env_id, c.env_options, 0}).act; },
          c.env_id, c.env_options, c.eval_episodes, c.seed + 1000);
      summary["zero_eval_mean"] = z.mean;
      for (json& r : summary["rounds"]) {
        r["score"] = e.mean != z.mean ? json((r["eval_mean"].get<double>() - z.mean) / (e.mean - z.mean)) : json();
      }
    }
    return summary;
  }

  core::ActorCritic& policy() { return policy_; }

 private:
  static core::PolicySpec spec(const ImitationConfig& c, const envs::Env& env) {
    core::PolicySpec s = c.policy;
    const envs::EnvSpec& e = env.spec();
    s.obs_dim = e.observation_space.flat_size();
    s.discrete = e.action_space.is_discrete();
    s.action_dim = s.discrete ? e.action_space.n : e.action_space.flat_size();
    return s;
  }

  json noise_json() const {
    if (c_.method != "dart") return json();
    return std::vector<double>(noise_.data(), noise_.data() + noise_.size());
  }

  // n labelled steps of the round's behaviour into round_obs_ / round_labels_.
  void collect(int round, long n) {
    const bool discrete = space_.is_discrete();
    const int obs_dim = static_cast<int>(obs_.size()), label_dim = discrete ? 1 : space_.flat_size();
    round_obs_.resize(obs_dim, n);
    round_labels_.resize(label_dim, n);
    const double follow_expert = c_.method == "dagger" && round > 0 ? std::pow(c_.beta, round) : 1.0;
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    std::normal_distribution<double> normal;
    for (long k = 0; k < n; ++k) {
      if (reset_) env_->reset(c_.seed * 1'000'003ULL + 17 + episodes_++, obs_);
      reset_ = false;
      std::int64_t expert_index = 0, action_index = 0;
      expert_act_(obs_, expert_index, expert_action_);
      round_obs_.col(k) = Eigen::Map<const Eigen::VectorXf>(obs_.data(), obs_dim);
      if (discrete) {
        round_labels_(0, k) = static_cast<float>(expert_index);
      } else {
        for (int j = 0; j < label_dim; ++j) {
          expert_action_[j] = std::clamp(expert_action_[j], space_.low[j], space_.high[j]);
          round_labels_(j, k) = expert_action_[j];
        }
      }
      // What is executed: the expert's action, the learner's, or the expert's with noise.
      action_index = expert_index;
      action_ = expert_action_;
      if (c_.method == "dagger" && uniform(rng_) >= follow_expert) {
        learner_act_(obs_, action_index, action_);
      } else if (c_.method == "dart") {
        if (discrete) {
          if (uniform(rng_) < noise_[0]) action_index = static_cast<std::int64_t>(uniform(rng_) * space_.n) % space_.n;
        } else {
          for (int j = 0; j < label_dim; ++j) {
            action_[j] = std::clamp(static_cast<float>(action_[j] + noise_[j] * normal(rng_)), space_.low[j], space_.high[j]);
          }
        }
      }
      const envs::StepResult r = discrete ? env_->step(envs::Action::discrete(action_index), obs_)
                                          : env_->step(envs::Action::continuous(action_), obs_);
      reset_ = r.terminated || r.truncated || (c_.rollout_steps > 0 && env_->elapsed_steps() >= c_.rollout_steps);
    }
  }

  // DART: the next round's noise matches the learner's error on the states this round visited,
  // measured before it is fitted on them (Laskey et al. 2017, the optimized covariance, here
  // diagonal). Nothing to measure before the first fit: the next round keeps its noise.
  void adapt_noise() {
    if (learner_.size() == 0) return;
    if (space_.is_discrete()) {
      std::vector<int> chosen;
      Eigen::MatrixXf unused;
      policy_.act_deterministic(round_obs_, chosen, unused);
      double disagree = 0;
      for (Eigen::Index k = 0; k < round_labels_.cols(); ++k) disagree += chosen[k] != static_cast<int>(round_labels_(0, k));
      noise_[0] = std::min(1.0, c_.noise_scale * disagree / static_cast<double>(round_labels_.cols()));
      return;
    }
    noise_ = (c_.noise_scale * learner_.squared_error(round_obs_, round_labels_)).cwiseSqrt();
  }

  evaluation::EpisodeStats evaluate_learner() {
    const evaluation::ActFn& act = learner_act_;
    return evaluation::evaluate([&act](envs::Env&) { return act; }, c_.env_id, c_.env_options, c_.eval_episodes,
                                c_.seed + 1000);
  }

  const ImitationConfig& c_;
  bool quiet_;
  std::unique_ptr<envs::Env> env_;
  envs::Space space_;
  core::ActorCritic policy_;
  learner::ImitationLearner learner_;
  evaluation::ActFn learner_act_, expert_act_;
  std::mt19937_64 rng_;
  std::vector<float> obs_, expert_action_, action_;
  Eigen::MatrixXf round_obs_, round_labels_;
  Eigen::VectorXd noise_;
  std::uint64_t episodes_ = 0;
  bool reset_ = true;  // episodes run on across rounds; a new one starts when one ends
};

}  // namespace

json imitate(const ImitationConfig& c, const ImitateOptions& options) {
  Imitation imitation(c, options.quiet);
  json summary = imitation.run();
  if (!options.out.empty()) {
    core::write_policy_file(options.out,
                            {{"env", c.env_id}, {"env_options", c.env_options}, {"algorithm", "imitation-" + c.method},
                             {"expert", c.expert}, {"labels", summary["labels"]}},
                            imitation.policy());
  }
  return summary;
}

}  // namespace ddsrl::experiment
