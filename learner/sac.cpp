#include "learner/sac.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/config.hpp"
#include "core/io/rng_state.hpp"
#include "core/nn/distributions.hpp"
#include "learner/algorithm.hpp"
#include "learner/off_policy_section.hpp"

namespace ddsrl::learner {

namespace nn = core::nn;

// ---- The losses (float for the learner, double for the tests). ----

template <class Scalar>
void SacLosses<Scalar>::target(const Net& actor, TwinCritic<Scalar>& critics, const Eigen::Ref<const Matrix>& next_obs,
                               const Matrix& eps, Scalar alpha, const Eigen::Ref<const Vector>& reward,
                               const Eigen::Ref<const Vector>& discount, Vector& y) {
  const Matrix& head = actor.forward(next_obs, cache_);
  nn::squashed_gaussian_sample<Scalar>(head, eps, pre_, u_, log_prob_);
  critics.target_min(next_obs, u_, q_);
  y = reward.array() + discount.array() * (q_.array() - alpha * log_prob_.array());
}

template <class Scalar>
Scalar SacLosses<Scalar>::actor_loss(const Net& actor, TwinCritic<Scalar>& critics, const Eigen::Ref<const Matrix>& obs,
                                     const Matrix& eps, Scalar alpha, Vector& grad, Vector& log_prob) {
  const Eigen::Index b = obs.cols();
  const Matrix& head = actor.forward(obs, cache_);
  nn::squashed_gaussian_sample<Scalar>(head, eps, pre_, u_, log_prob);
  // d/du of -mean(min Q): the critics' input gradient with weights -1/B.
  c_.setConstant(b, Scalar(-1) / Scalar(b));
  critics.value_and_action_grad(obs, u_, c_, true, q_, du_);
  const Scalar loss = (alpha * log_prob.array() - q_.array()).mean();
  c_.setConstant(b, alpha / Scalar(b));  // d loss / d log_prob
  nn::squashed_gaussian_backward<Scalar>(head, eps, u_, du_, c_, dhead_);
  actor.backward(cache_, dhead_, grad);
  return loss;
}

template <class Scalar>
Scalar SacLosses<Scalar>::temperature_loss(Scalar log_alpha, const Vector& log_prob, Scalar target_entropy,
                                           Scalar& grad) {
  const Scalar m = (log_prob.array() + target_entropy).mean();
  grad = -m;
  return -log_alpha * m;
}

template class SacLosses<float>;
template class SacLosses<double>;

// ---- The learner. ----

namespace {

std::vector<int> critic_hidden(const SacConfig& c, const core::SquashedPolicy& policy) {
  return c.critic_hidden.empty() ? policy.spec().hidden : c.critic_hidden;
}

core::SquashedPolicy& stochastic(core::SquashedPolicy& p) {
  if (!p.stochastic()) throw std::invalid_argument("SAC needs a stochastic squashed policy");
  return p;
}

std::mt19937_64 seeded(std::uint64_t seed) { return std::mt19937_64(seed * 6364136223846793005ULL + 1442695040888963407ULL); }

}  // namespace

Sac::Sac(core::SquashedPolicy& policy, SacConfig config, std::uint64_t seed)
    : policy_(stochastic(policy)),
      config_(std::move(config)),
      rng_(seeded(seed)),
      critics_(policy.spec().obs_dim, policy.spec().action_dim, critic_hidden(config_, policy), config_.critic_activation,
               rng_),
      log_alpha_(std::log(config_.ent_coef)),
      target_entropy_(config_.set_target_entropy ? config_.target_entropy
                                                 : -static_cast<float>(policy.spec().action_dim)),
      actor_adam_(policy.net().num_params(), {config_.learning_rate}),
      critic_adam_{nn::Adam(critics_.q(0).num_params(), {config_.learning_rate}),
                   nn::Adam(critics_.q(1).num_params(), {config_.learning_rate})},
      alpha_adam_(1, {config_.learning_rate}),
      alpha_param_(1),
      alpha_grad_(1) {
  if (!config_.action_bias) zero_action_bias(policy_.net(), policy_.spec().action_dim);
}

SacStats Sac::update(const core::TransitionBatch& batch, float progress, std::vector<double>& priorities) {
  const SacConfig& c = config_;
  const int b = batch.size(), a = policy_.spec().action_dim;
  const nn::Mlp<float>& actor = policy_.net();
  const float alpha = std::exp(log_alpha_);  // this step's value, before the temperature's own step
  std::normal_distribution<float> normal(0.0f, 1.0f);
  auto fill_noise = [&] {
    eps_.resize(a, b);
    for (Eigen::Index i = 0; i < eps_.size(); ++i) eps_.data()[i] = normal(rng_);
  };
  SacStats stats;

  // Critics: regress both onto the soft clipped double-Q target.
  fill_noise();
  reward_ = c.reward_scale * batch.reward;
  losses_.target(actor, critics_, batch.next_obs, eps_, alpha, reward_, batch.discount, y_);
  importance_weights(batch, c.per_beta_start + (1.0 - c.per_beta_start) * std::clamp(progress, 0.0f, 1.0f), weight_);
  policy_.to_unit(batch.action, unit_);
  for (Eigen::VectorXf& g : critic_grad_) g.setZero(critics_.q(0).num_params());
  stats.critic_loss = critics_.regress(batch.obs, unit_, y_, weight_, 0.5f, critic_grad_[0], critic_grad_[1], &abs_td_);
  for (int i = 0; i < 2; ++i) critic_adam_[i].step(critics_.q(i).params(), critic_grad_[i]);
  stats.mean_q = critics_.last_mean_q();
  priorities.resize(static_cast<std::size_t>(b));
  for (int j = 0; j < b; ++j) priorities[j] = abs_td_[j] + c.priority_epsilon;

  // Actor, through the critics just updated.
  fill_noise();
  actor_grad_.setZero(actor.num_params());
  stats.actor_loss = losses_.actor_loss(actor, critics_, batch.obs, eps_, alpha, actor_grad_, log_prob_);
  if (!c.action_bias) drop_action_bias(actor, a, actor_grad_);
  actor_adam_.step(policy_.net().params(), actor_grad_);
  if (!c.action_bias) zero_action_bias(policy_.net(), a);  // also after a restored optimizer state
  stats.mean_log_prob = log_prob_.mean();

  // Temperature.
  if (c.auto_entropy) {
    float g = 0;
    stats.ent_coef_loss = SacLosses<float>::temperature_loss(log_alpha_, log_prob_, target_entropy_, g);
    alpha_param_[0] = log_alpha_;
    alpha_grad_[0] = g;
    alpha_adam_.step(alpha_param_, alpha_grad_);
    log_alpha_ = alpha_param_[0];
  }
  stats.ent_coef = alpha;

  ++updates_;
  if (updates_ % c.target_update_every == 0) critics_.polyak(c.tau);
  stats.updates = updates_;
  return stats;
}

void Sac::learn(const core::TransitionBatch& batch, float progress, std::vector<double>& priorities,
                core::Metrics& metrics) {
  const SacStats s = update(batch, progress, priorities);
  core::set_metric(metrics, "train/actor_loss", s.actor_loss);
  core::set_metric(metrics, "train/critic_loss", s.critic_loss);
  core::set_metric(metrics, "train/ent_coef", s.ent_coef);
  if (config_.auto_entropy) core::set_metric(metrics, "train/ent_coef_loss", s.ent_coef_loss);
  core::set_metric(metrics, "train/q_mean", s.mean_q);
  core::set_metric(metrics, "train/n_updates", static_cast<double>(s.updates));
  core::set_metric(metrics, "train/learning_rate", config_.learning_rate);
}

void Sac::save_state(core::io::Writer& out) const {
  write_state_header(out, "sac", 1);
  out.i64(updates_);
  core::io::write_rng(out, rng_);
  out.floats({&log_alpha_, 1});
  critics_.save(out);
  actor_adam_.save_state(out);
  critic_adam_[0].save_state(out);
  critic_adam_[1].save_state(out);
  alpha_adam_.save_state(out);
}

void Sac::load_state(core::io::Reader& in) {
  read_state_header(in, "sac", 1);
  const std::int64_t updates = in.i64("sac updates");
  if (updates < 0) in.fail("sac updates", "a negative count");
  std::mt19937_64 rng = core::io::read_rng(in, "sac generator");
  const std::vector<float> log_alpha = in.floats("sac log_alpha", 1);
  if (log_alpha.size() != 1 || !std::isfinite(log_alpha[0])) in.fail("sac log_alpha", "not one finite value");
  TwinCritic<float> critics = critics_;
  critics.load(in);
  nn::Adam actor = actor_adam_, critic0 = critic_adam_[0], critic1 = critic_adam_[1], alpha = alpha_adam_;
  actor.load_state(in);
  critic0.load_state(in);
  critic1.load_state(in);
  alpha.load_state(in);
  updates_ = static_cast<long>(updates);
  rng_ = rng;
  log_alpha_ = log_alpha[0];
  critics_ = std::move(critics);
  actor_adam_ = std::move(actor);
  critic_adam_[0] = std::move(critic0);
  critic_adam_[1] = std::move(critic1);
  alpha_adam_ = std::move(alpha);
}

// ---- The registry entry: the `sac:` section (learner, replay and warm-up). ----

namespace {

struct SacSettings {
  SacConfig learner;
  core::ReplaySpec replay;
  bool scale_obs = false;  // map a bounded observation box onto [-1, 1]
};

class SacAlgorithm final : public Algorithm {
 public:
  explicit SacAlgorithm(SacSettings s) : s_(std::move(s)) {}

  core::ExperienceKind experience() const override { return core::ExperienceKind::kTransitions; }
  float gamma() const override { return s_.learner.gamma; }
  std::string unsuitable(const Problem& p) const override {
    return p.network.discrete ? "algorithm sac needs a continuous (box) action space" : "";
  }

  std::unique_ptr<core::Model> make_model(const Problem& p, std::uint64_t seed) const override {
    return make_squashed_policy(p, true, s_.scale_obs, "sac", seed);
  }

  std::unique_ptr<TransitionLearner> make_transition_learner(core::Model& model, const Problem&,
                                                             std::uint64_t seed) const override {
    auto* policy = dynamic_cast<core::SquashedPolicy*>(&model);
    if (policy == nullptr) throw std::invalid_argument("sac needs a squashed policy, not " + model.layout().kind);
    return std::make_unique<Sac>(*policy, s_.learner, seed + 1);
  }

  core::ActingSpec acting(const Problem&) const override {
    core::ActingSpec a;
    a.behaviour = "squashed_gaussian";
    a.warmup_steps = s_.replay.learning_starts;  // uniform random actions until learning starts (SB3)
    return a;
  }

  core::ReplaySpec replay() const override { return s_.replay; }

 private:
  SacSettings s_;
};

}  // namespace

std::unique_ptr<Algorithm> configure_sac(core::ConfigNode& q) {
  SacSettings s;
  SacConfig& l = s.learner;
  l.gamma = static_cast<float>(q.number("gamma", l.gamma, 0, 1));
  l.tau = static_cast<float>(q.number("tau", l.tau, 1e-9, 1));
  l.learning_rate = static_cast<float>(q.number("learning_rate", l.learning_rate, 1e-12, 10));
  l.batch_size = static_cast<int>(q.integer("batch_size", l.batch_size, 1, 1 << 20));
  // ent_coef: "auto" (learned from 1), "auto_X" (learned from X) or a fixed number, as in SB3.
  const std::string ent = q.text("ent_coef", "auto");
  try {
    auto parse = [](const std::string& t) {
      std::size_t used = 0;
      const double v = std::stod(t, &used);
      if (used != t.size()) throw std::invalid_argument(t);
      return static_cast<float>(v);
    };
    l.auto_entropy = ent == "auto" || ent.rfind("auto_", 0) == 0;
    l.ent_coef = ent == "auto" ? 1.0f : parse(l.auto_entropy ? ent.substr(5) : ent);
  } catch (const std::exception&) {
    throw core::ConfigError(q.file() + ": sac.ent_coef: expected auto, auto_<start> or a number, not '" + ent + "'");
  }
  if (!(l.ent_coef > 0 && l.ent_coef < 1e6)) {
    throw core::ConfigError(q.file() + ": sac.ent_coef: the temperature must be positive and finite");
  }
  if (q.has("target_entropy")) {
    l.set_target_entropy = true;
    l.target_entropy = static_cast<float>(q.number("target_entropy", 0, -1e6, 1e6));
  }
  l.target_update_every = static_cast<int>(q.integer("target_update_every", l.target_update_every, 1, 1 << 30));
  l.reward_scale = static_cast<float>(q.number("reward_scale", l.reward_scale, 1e-9, 1e9));
  for (long h : q.integers("critic_hidden", {}, 1, 1 << 16)) l.critic_hidden.push_back(static_cast<int>(h));
  l.critic_activation = nn::activation_from_string(q.choice("critic_activation", "relu", {"relu", "tanh"}));
  l.action_bias = q.flag("action_bias", l.action_bias);
  l.per_beta_start = static_cast<float>(q.number("per_beta_start", l.per_beta_start, 0, 1));
  s.scale_obs = q.flag("scale_obs", s.scale_obs);
  core::ReplaySpec defaults;
  defaults.gamma = l.gamma;
  defaults.batch_size = l.batch_size;
  defaults.buffer_size = 1000000;
  defaults.learning_starts = 100;
  s.replay = read_replay_section(q, defaults, "sac");
  return std::make_unique<SacAlgorithm>(std::move(s));
}

}  // namespace ddsrl::learner
