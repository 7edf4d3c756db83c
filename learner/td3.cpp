#include "learner/td3.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/config.hpp"
#include "core/io/rng_state.hpp"
#include "learner/algorithm.hpp"
#include "learner/off_policy_section.hpp"

namespace ddsrl::learner {

namespace nn = core::nn;

// ---- The losses (float for the learner, double for the tests). ----

template <class Scalar>
void Td3Losses<Scalar>::target(const Net& target_actor, TwinCritic<Scalar>& critics,
                               const Eigen::Ref<const Matrix>& next_obs, const Matrix& noise, Scalar noise_clip,
                               const Eigen::Ref<const Vector>& reward, const Eigen::Ref<const Vector>& discount,
                               Vector& y) {
  const Matrix& mu = target_actor.forward(next_obs, cache_);
  u_ = (mu.array() + noise.array().max(-noise_clip).min(noise_clip)).max(Scalar(-1)).min(Scalar(1));
  critics.target_min(next_obs, u_, q_);
  y = reward.array() + discount.array() * q_.array();
}

template <class Scalar>
Scalar Td3Losses<Scalar>::actor_loss(const Net& actor, TwinCritic<Scalar>& critics, const Eigen::Ref<const Matrix>& obs,
                                     Vector& grad) {
  const Eigen::Index b = obs.cols();
  u_ = actor.forward(obs, cache_);
  c_.setConstant(b, Scalar(-1) / Scalar(b));
  critics.value_and_action_grad(obs, u_, c_, false, q_, du_);  // Q_1 only, as the paper
  actor.backward(cache_, du_, grad);  // the head's tanh is the network's output activation
  return -q_.mean();
}

template class Td3Losses<float>;
template class Td3Losses<double>;

// ---- The learner. ----

namespace {

core::SquashedPolicy& deterministic(core::SquashedPolicy& p) {
  if (p.stochastic()) throw std::invalid_argument("TD3 needs a deterministic squashed policy");
  return p;
}

std::vector<int> critic_hidden(const Td3Config& c, const core::SquashedPolicy& policy) {
  return c.critic_hidden.empty() ? policy.spec().hidden : c.critic_hidden;
}

std::mt19937_64 seeded(std::uint64_t seed) { return std::mt19937_64(seed * 6364136223846793005ULL + 1442695040888963407ULL); }

}  // namespace

Td3::Td3(core::SquashedPolicy& policy, Td3Config config, std::uint64_t seed)
    : policy_(deterministic(policy)),
      config_(std::move(config)),
      rng_(seeded(seed)),
      target_actor_(policy.net()),
      critics_(policy.spec().obs_dim, policy.spec().action_dim, critic_hidden(config_, policy), config_.critic_activation,
               rng_),
      actor_adam_(policy.net().num_params(), {config_.learning_rate}),
      critic_adam_{nn::Adam(critics_.q(0).num_params(), {config_.learning_rate}),
                   nn::Adam(critics_.q(1).num_params(), {config_.learning_rate})} {
  if (!config_.action_bias) {
    zero_action_bias(policy_.net(), policy_.spec().action_dim);
    zero_action_bias(target_actor_, policy_.spec().action_dim);
  }
}

Td3Stats Td3::update(const core::TransitionBatch& batch, float progress, std::vector<double>& priorities) {
  const Td3Config& c = config_;
  const int b = batch.size(), a = policy_.spec().action_dim;
  ++updates_;  // counted first, so the actor moves at steps policy_delay, 2 policy_delay, ... (SB3)

  // Critics, towards the smoothed clipped double-Q target.
  std::normal_distribution<float> normal(0.0f, c.target_policy_noise);
  noise_.resize(a, b);
  for (Eigen::Index i = 0; i < noise_.size(); ++i) noise_.data()[i] = normal(rng_);
  reward_ = c.reward_scale * batch.reward;
  losses_.target(target_actor_, critics_, batch.next_obs, noise_, c.target_noise_clip, reward_, batch.discount, y_);
  importance_weights(batch, c.per_beta_start + (1.0 - c.per_beta_start) * std::clamp(progress, 0.0f, 1.0f), weight_);
  policy_.to_unit(batch.action, unit_);
  for (Eigen::VectorXf& g : critic_grad_) g.setZero(critics_.q(0).num_params());
  Td3Stats stats;
  stats.critic_loss = critics_.regress(batch.obs, unit_, y_, weight_, 1.0f, critic_grad_[0], critic_grad_[1], &abs_td_);
  for (int i = 0; i < 2; ++i) critic_adam_[i].step(critics_.q(i).params(), critic_grad_[i]);
  stats.mean_q = critics_.last_mean_q();
  priorities.resize(static_cast<std::size_t>(b));
  for (int j = 0; j < b; ++j) priorities[j] = abs_td_[j] + c.priority_epsilon;

  // Delayed: the actor, then every target.
  if (updates_ % c.policy_delay == 0) {
    actor_grad_.setZero(policy_.net().num_params());
    last_actor_loss_ = losses_.actor_loss(policy_.net(), critics_, batch.obs, actor_grad_);
    if (!c.action_bias) drop_action_bias(policy_.net(), a, actor_grad_);
    actor_adam_.step(policy_.net().params(), actor_grad_);
    critics_.polyak(c.tau);
    target_actor_.params() = c.tau * policy_.net().params() + (1.0f - c.tau) * target_actor_.params();
    if (!c.action_bias) {  // also after a restored optimizer state or target actor
      zero_action_bias(policy_.net(), a);
      zero_action_bias(target_actor_, a);
    }
    ++actor_updates_;
  }
  stats.actor_loss = last_actor_loss_;
  stats.updates = updates_;
  stats.actor_updates = actor_updates_;
  return stats;
}

void Td3::learn(const core::TransitionBatch& batch, float progress, std::vector<double>& priorities,
                core::Metrics& metrics) {
  const Td3Stats s = update(batch, progress, priorities);
  core::set_metric(metrics, "train/actor_loss", s.actor_loss);
  core::set_metric(metrics, "train/critic_loss", s.critic_loss);
  core::set_metric(metrics, "train/q_mean", s.mean_q);
  core::set_metric(metrics, "train/n_updates", static_cast<double>(s.updates));
  core::set_metric(metrics, "train/learning_rate", config_.learning_rate);
}

void Td3::save_state(core::io::Writer& out) const {
  write_state_header(out, "td3", 1);
  out.i64(updates_);
  out.i64(actor_updates_);
  out.floats({&last_actor_loss_, 1});
  core::io::write_rng(out, rng_);
  target_actor_.save(out);
  critics_.save(out);
  actor_adam_.save_state(out);
  critic_adam_[0].save_state(out);
  critic_adam_[1].save_state(out);
}

void Td3::load_state(core::io::Reader& in) {
  read_state_header(in, "td3", 1);
  const std::int64_t updates = in.i64("td3 updates"), actor_updates = in.i64("td3 actor updates");
  if (updates < 0 || actor_updates < 0 || actor_updates > updates) in.fail("td3 updates", "counts out of order");
  const std::vector<float> last_loss = in.floats("td3 last actor loss", 1);
  if (last_loss.size() != 1) in.fail("td3 last actor loss", "not one value");
  std::mt19937_64 rng = core::io::read_rng(in, "td3 generator");
  nn::Mlp<float> target = nn::Mlp<float>::load(in);
  if (!(target.spec() == target_actor_.spec())) in.fail("td3 target actor", "its layout is not the actor's");
  TwinCritic<float> critics = critics_;
  critics.load(in);
  nn::Adam actor = actor_adam_, critic0 = critic_adam_[0], critic1 = critic_adam_[1];
  actor.load_state(in);
  critic0.load_state(in);
  critic1.load_state(in);
  updates_ = static_cast<long>(updates);
  actor_updates_ = static_cast<long>(actor_updates);
  last_actor_loss_ = last_loss[0];
  rng_ = rng;
  target_actor_ = std::move(target);
  critics_ = std::move(critics);
  actor_adam_ = std::move(actor);
  critic_adam_[0] = std::move(critic0);
  critic_adam_[1] = std::move(critic1);
}

// ---- The registry entry: the `td3:` section (learner, replay and exploration). ----

namespace {

struct Td3Settings {
  Td3Config learner;
  core::ReplaySpec replay;
  core::ActingSpec acting;  // the exploration noise
  bool scale_obs = false;   // map a bounded observation box onto [-1, 1]
};

class Td3Algorithm final : public Algorithm {
 public:
  explicit Td3Algorithm(Td3Settings s) : s_(std::move(s)) {}

  core::ExperienceKind experience() const override { return core::ExperienceKind::kTransitions; }
  float gamma() const override { return s_.learner.gamma; }
  std::string unsuitable(const Problem& p) const override {
    return p.network.discrete ? "algorithm td3 needs a continuous (box) action space" : "";
  }

  std::unique_ptr<core::Model> make_model(const Problem& p, std::uint64_t seed) const override {
    return make_squashed_policy(p, false, s_.scale_obs, "td3", seed);
  }

  std::unique_ptr<TransitionLearner> make_transition_learner(core::Model& model, const Problem&,
                                                             std::uint64_t seed) const override {
    auto* policy = dynamic_cast<core::SquashedPolicy*>(&model);
    if (policy == nullptr) throw std::invalid_argument("td3 needs a squashed policy, not " + model.layout().kind);
    return std::make_unique<Td3>(*policy, s_.learner, seed + 1);
  }

  core::ActingSpec acting(const Problem&) const override { return s_.acting; }
  core::ReplaySpec replay() const override { return s_.replay; }

 private:
  Td3Settings s_;
};

}  // namespace

std::unique_ptr<Algorithm> configure_td3(core::ConfigNode& q) {
  Td3Settings s;
  Td3Config& l = s.learner;
  l.gamma = static_cast<float>(q.number("gamma", l.gamma, 0, 1));
  l.tau = static_cast<float>(q.number("tau", l.tau, 1e-9, 1));
  l.learning_rate = static_cast<float>(q.number("learning_rate", l.learning_rate, 1e-12, 10));
  l.batch_size = static_cast<int>(q.integer("batch_size", l.batch_size, 1, 1 << 20));
  l.policy_delay = static_cast<int>(q.integer("policy_delay", l.policy_delay, 1, 1 << 20));
  l.target_policy_noise = static_cast<float>(q.number("target_policy_noise", l.target_policy_noise, 1e-9, 10));
  l.target_noise_clip = static_cast<float>(q.number("target_noise_clip", l.target_noise_clip, 0, 10));
  l.reward_scale = static_cast<float>(q.number("reward_scale", l.reward_scale, 1e-9, 1e9));
  for (long h : q.integers("critic_hidden", {}, 1, 1 << 16)) l.critic_hidden.push_back(static_cast<int>(h));
  l.critic_activation = nn::activation_from_string(q.choice("critic_activation", "relu", {"relu", "tanh"}));
  l.action_bias = q.flag("action_bias", l.action_bias);
  l.per_beta_start = static_cast<float>(q.number("per_beta_start", l.per_beta_start, 0, 1));
  s.scale_obs = q.flag("scale_obs", s.scale_obs);
  core::ActingSpec& a = s.acting;
  a.behaviour = "gaussian_noise";
  a.noise_type = q.choice("noise_type", "normal", {"normal", "ornstein_uhlenbeck"});
  a.noise_std = static_cast<float>(q.number("noise_std", 0.1, 0, 10));
  a.ou_theta = static_cast<float>(q.number("ou_theta", a.ou_theta, 0, 1e3));
  a.ou_dt = static_cast<float>(q.number("ou_dt", a.ou_dt, 1e-9, 1e3));
  core::ReplaySpec defaults;
  defaults.gamma = l.gamma;
  defaults.batch_size = l.batch_size;
  defaults.buffer_size = 1000000;
  defaults.learning_starts = 100;
  s.replay = read_replay_section(q, defaults, "td3");
  a.warmup_steps = s.replay.learning_starts;  // uniform random actions until learning starts (SB3)
  return std::make_unique<Td3Algorithm>(std::move(s));
}

}  // namespace ddsrl::learner
