#include "learner/dqn.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/config.hpp"
#include "core/nn/distributions.hpp"
#include "learner/algorithm.hpp"
#include "learner/gradient_sync.hpp"

namespace ddsrl::learner {

namespace nn = core::nn;

Dqn::Dqn(core::QNetwork& q, DqnConfig config)
    : q_(q.net()),
      dueling_(q.dueling()),
      target_(q.net()),
      config_(config),
      adam_(q.net().num_params(), {config.learning_rate, 0.9f, 0.999f, config.adam_eps}),
      grad_(q.net().num_params()) {}

DqnStats Dqn::update(const core::TransitionBatch& batch, float progress, std::vector<double>& priorities) {
  const DqnConfig& c = config_;
  const int b = batch.size();

  // Targets: r + discount * Q_target(s', argmax_a Q_online(s', a)) (double DQN), or the
  // target net's max (plain DQN). `discount` is gamma^n, or 0 after termination.
  core::QNetwork::q_values(target_, dueling_, batch.next_obs, next_target_cache_, q_next_target_);
  if (c.double_q) core::QNetwork::q_values(q_, dueling_, batch.next_obs, next_online_cache_, q_next_online_);

  // Importance weights w_i = (N P_i)^-beta / max_j w_j, beta annealed from beta_start to 1.
  const double beta = c.per_beta_start + (1.0 - c.per_beta_start) * std::clamp(progress, 0.0f, 1.0f);
  weight_.assign(static_cast<std::size_t>(b), 1.0);
  double max_w = 0;
  for (int j = 0; j < b; ++j) {
    weight_[j] = std::pow(static_cast<double>(batch.table_size) * batch.probabilities[j], -beta);
    max_w = std::max(max_w, weight_[j]);
  }
  if (sync_ != nullptr && c.prioritized) max_w = sync_->max(max_w);  // of the whole batch
  for (double& w : weight_) w /= max_w;

  core::QNetwork::q_values(q_, dueling_, batch.obs, cache_, q_now_);
  dq_.setZero(q_now_.rows(), b);
  priorities.resize(static_cast<std::size_t>(b));
  DqnStats stats;
  double loss = 0, abs_td = 0, mean_q = 0;
  for (int j = 0; j < b; ++j) {
    const int a = static_cast<int>(batch.action(0, j));
    Eigen::Index next_a = 0;
    if (c.double_q) {
      q_next_online_.col(j).maxCoeff(&next_a);
    } else {
      q_next_target_.col(j).maxCoeff(&next_a);
    }
    const float target = batch.reward[j] + batch.discount[j] * q_next_target_(next_a, j);
    const float td = q_now_(a, j) - target;
    const float huber_grad = std::clamp(td, -c.huber_delta, c.huber_delta);
    const float abs = std::abs(td);
    loss += weight_[j] * (abs <= c.huber_delta ? 0.5 * td * td : c.huber_delta * (abs - 0.5 * c.huber_delta));
    dq_(a, j) = static_cast<float>(weight_[j]) * huber_grad / b;
    priorities[j] = abs + c.priority_epsilon;
    abs_td += abs;
    mean_q += q_now_(a, j);
  }

  grad_.setZero();
  if (dueling_) {
    nn::dueling_q_backward<float>(dq_, dhead_);
    q_.backward(cache_, dhead_, grad_);
  } else {
    q_.backward(cache_, dq_, grad_);
  }
  // Data-parallel: each part's gradient is its mean over b; their mean is the whole batch's.
  if (sync_ != nullptr) sync_->mean(grad_);
  stats.grad_norm = nn::clip_grad_norm(grad_, c.max_grad_norm);
  adam_.step(q_.params(), grad_);

  ++updates_;
  if (updates_ % c.target_update_every == 0) {
    if (c.tau >= 1.0f) {
      target_.params() = q_.params();
    } else {
      target_.params() = c.tau * q_.params() + (1.0f - c.tau) * target_.params();
    }
  }
  stats.loss = static_cast<float>(loss / b);
  stats.mean_abs_td = static_cast<float>(abs_td / b);
  stats.mean_q = static_cast<float>(mean_q / b);
  stats.updates = updates_;
  return stats;
}

void Dqn::learn(const core::TransitionBatch& batch, float progress, std::vector<double>& priorities,
                core::Metrics& metrics) {
  const DqnStats s = update(batch, progress, priorities);
  core::set_metric(metrics, "train/loss", s.loss);
  core::set_metric(metrics, "train/q_mean", s.mean_q);
  core::set_metric(metrics, "train/td_error", s.mean_abs_td);
  core::set_metric(metrics, "train/n_updates", static_cast<double>(s.updates));
  core::set_metric(metrics, "train/learning_rate", config_.learning_rate);
  core::set_metric(metrics, "train/grad_norm", s.grad_norm);
}

void Dqn::save_state(core::io::Writer& out) const {
  write_state_header(out, "dqn", 1);
  out.i64(updates_);
  target_.save(out);
  adam_.save_state(out);
}

void Dqn::load_state(core::io::Reader& in) {
  read_state_header(in, "dqn", 1);
  const std::int64_t updates = in.i64("dqn updates");
  if (updates < 0) in.fail("dqn updates", "a negative count");
  nn::Mlp<float> target = nn::Mlp<float>::load(in);
  if (!(target.spec() == q_.spec())) in.fail("dqn target network", "its layout is not the online network's");
  nn::Adam adam = adam_;
  adam.load_state(in);
  updates_ = static_cast<long>(updates);
  target_ = std::move(target);
  adam_ = std::move(adam);
}

// ---- The registry entry: the `dqn:` section (learner, replay and exploration). ----

namespace {

struct DqnSettings {
  DqnConfig learner;
  core::ReplaySpec replay;
  core::EpsilonSchedule epsilon;  // steps: as a fraction of the budget (epsilon_fraction)
  float epsilon_fraction = 0.16f;
  double output_gain = 1.0;  // orthogonal-init gain of the Q head
  bool scale_obs = false;    // map a bounded observation box onto [-1, 1]
};

class DqnAlgorithm final : public Algorithm {
 public:
  explicit DqnAlgorithm(DqnSettings s) : s_(std::move(s)) {}

  core::ExperienceKind experience() const override { return core::ExperienceKind::kTransitions; }
  float gamma() const override { return s_.learner.gamma; }
  std::string unsuitable(const Problem& p) const override {
    return p.network.discrete ? "" : "algorithm dqn needs a discrete action space";
  }

  std::unique_ptr<core::Model> make_model(const Problem& p, std::uint64_t seed) const override {
    core::QNetworkSpec q;
    q.obs_dim = p.network.obs_dim;
    q.num_actions = p.network.action_dim;
    q.hidden = p.network.hidden;
    q.activation = p.network.activation;
    q.dueling = s_.learner.dueling;
    q.output_gain = s_.output_gain;
    if (s_.scale_obs) {
      for (std::size_t j = 0; j < p.obs_low.size(); ++j) {
        const double lo = p.obs_low[j], hi = p.obs_high[j];
        if (!(hi - lo < 1e30)) {
          throw std::invalid_argument("dqn.scale_obs needs a bounded observation space; dimension " +
                                      std::to_string(j) + " is unbounded");
        }
        q.obs_scale.push_back(static_cast<float>(2.0 / (hi - lo)));
        q.obs_offset.push_back(static_cast<float>(-(hi + lo) / (hi - lo)));
      }
    }
    return std::make_unique<core::QNetwork>(std::move(q), seed);
  }

  std::unique_ptr<TransitionLearner> make_transition_learner(core::Model& model, const Problem&,
                                                             std::uint64_t) const override {
    auto* q = dynamic_cast<core::QNetwork*>(&model);
    if (q == nullptr) throw std::invalid_argument("dqn needs a Q network, not " + model.layout().kind);
    return std::make_unique<Dqn>(*q, s_.learner);
  }

  core::ActingSpec acting(const Problem& p) const override {
    core::ActingSpec a;
    a.behaviour = "epsilon_greedy";
    a.epsilon = s_.epsilon;
    a.epsilon.steps = std::max(1.0, static_cast<double>(s_.epsilon_fraction) * p.total_env_steps);
    return a;
  }

  core::ReplaySpec replay() const override { return s_.replay; }

  std::shared_ptr<const Algorithm> data_parallel_part(int learners, std::string& why) const override {
    if (learners < 1 || s_.learner.batch_size % learners != 0) {
      why = "dqn.batch_size " + std::to_string(s_.learner.batch_size) + " is not a multiple of fleet.learners " +
            std::to_string(learners) + ": each learner samples an equal part of every batch";
      return nullptr;
    }
    DqnSettings part = s_;
    part.learner.batch_size /= learners;
    part.replay.batch_size = part.learner.batch_size;
    return std::make_shared<DqnAlgorithm>(std::move(part));
  }

 private:
  DqnSettings s_;
};

}  // namespace

std::unique_ptr<Algorithm> configure_dqn(core::ConfigNode& q) {
  DqnSettings s;
  DqnConfig& l = s.learner;
  core::ReplaySpec& r = s.replay;
  l.gamma = static_cast<float>(q.number("gamma", l.gamma, 0, 1));
  l.learning_rate = static_cast<float>(q.number("learning_rate", l.learning_rate, 1e-12, 10));
  l.batch_size = static_cast<int>(q.integer("batch_size", l.batch_size, 1, 1 << 20));
  l.double_q = q.flag("double_q", l.double_q);
  l.dueling = q.flag("dueling", l.dueling);
  l.huber_delta = static_cast<float>(q.number("huber_delta", l.huber_delta, 1e-9, 1e9));
  l.target_update_every = static_cast<int>(q.integer("target_update_every", l.target_update_every, 1, 1 << 30));
  l.tau = static_cast<float>(q.number("tau", l.tau, 1e-9, 1));
  l.max_grad_norm = static_cast<float>(q.number("max_grad_norm", l.max_grad_norm, 1e-9, 1e9));
  l.per_beta_start = static_cast<float>(q.number("per_beta_start", l.per_beta_start, 0, 1));
  r.n_step = static_cast<int>(q.integer("n_step", r.n_step, 1, 1000));
  r.buffer_size = q.integer("buffer_size", r.buffer_size, 1, 1L << 32);
  r.learning_starts = q.integer("learning_starts", r.learning_starts, 1, 1L << 32);
  r.sampler = q.choice("sampler", r.sampler, {"uniform", "prioritized"});
  r.priority_exponent = q.number("priority_exponent", r.priority_exponent, 0, 1);
  r.samples_per_insert = q.number("samples_per_insert", r.samples_per_insert, 1e-6, 1e6);
  r.error_buffer = q.number("error_buffer", r.error_buffer, 0, 1e12);
  s.epsilon.start = static_cast<float>(q.number("epsilon_start", 1.0, 0, 1));
  s.epsilon.end = static_cast<float>(q.number("epsilon_end", 0.04, 0, 1));
  s.epsilon_fraction = static_cast<float>(q.number("epsilon_fraction", s.epsilon_fraction, 0, 1));
  s.output_gain = q.number("output_gain", s.output_gain, 0, 100);
  s.scale_obs = q.flag("scale_obs", s.scale_obs);
  if (r.learning_starts > r.buffer_size) {
    throw core::ConfigError(q.file() + ": dqn.learning_starts exceeds dqn.buffer_size: learning could never start");
  }
  r.gamma = l.gamma;
  r.batch_size = l.batch_size;
  l.prioritized = r.sampler == "prioritized";
  return std::make_unique<DqnAlgorithm>(std::move(s));
}

}  // namespace ddsrl::learner
