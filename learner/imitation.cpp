#include "learner/imitation.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

#include "core/config.hpp"
#include "core/io/rng_state.hpp"
#include "core/nn/distributions.hpp"
#include "learner/on_policy_algorithm.hpp"

namespace ddsrl::learner {

using Matrix = Eigen::MatrixXf;
using Vector = Eigen::VectorXf;
namespace nn = core::nn;

ImitationLearner::ImitationLearner(core::ActorCritic& policy, ImitationHyperparameters hp, std::uint64_t seed)
    : policy_(policy),
      hp_(hp),
      rng_(seed),
      optimizer_(policy.policy().num_params(), {hp.learning_rate, 0.9f, 0.999f, 1e-8f}),
      obs_dim_(policy.spec().obs_dim),
      label_dim_(policy.spec().discrete ? 1 : policy.spec().action_dim),
      discrete_(policy.spec().discrete) {
  if (hp.batch_size < 1 || hp.updates_per_round < 1) {
    throw std::invalid_argument("imitation: batch_size and updates_per_round must be at least 1");
  }
  if (!(hp.learning_rate >= 0) || !(hp.max_grad_norm >= 0)) {
    throw std::invalid_argument("imitation: learning_rate and max_grad_norm must be >= 0");
  }
}

void ImitationLearner::add(const Eigen::Ref<const Eigen::MatrixXf>& obs, const Eigen::Ref<const Eigen::MatrixXf>& labels) {
  if (obs.rows() != obs_dim_ || labels.rows() != label_dim_ || obs.cols() != labels.cols()) {
    throw std::invalid_argument("imitation: " + std::to_string(obs.cols()) + " observations of " +
                                std::to_string(obs.rows()) + " and " + std::to_string(labels.cols()) + " labels of " +
                                std::to_string(labels.rows()) + " values, expected " + std::to_string(obs_dim_) +
                                " and " + std::to_string(label_dim_) + " per sample");
  }
  if (!obs.allFinite() || !labels.allFinite()) throw std::invalid_argument("imitation: a non-finite observation or label");
  if (discrete_) {
    const int n = policy_.spec().action_dim;
    for (Eigen::Index b = 0; b < labels.cols(); ++b) {
      const float a = labels(0, b);
      if (a != std::floor(a) || a < 0 || a >= n) {
        throw std::invalid_argument("imitation: label " + std::to_string(a) + " is not an action index in [0, " +
                                    std::to_string(n) + ")");
      }
    }
  }
  if (obs.cols() == 0) return;
  if (policy_.normalizer().enabled()) policy_.normalizer().update(obs);
  const long before = size_;
  size_ += obs.cols();
  obs_.resize(static_cast<std::size_t>(size_) * obs_dim_);
  labels_.resize(static_cast<std::size_t>(size_) * label_dim_);
  Eigen::Map<Matrix>(obs_.data() + before * obs_dim_, obs_dim_, obs.cols()) = obs;
  Eigen::Map<Matrix>(labels_.data() + before * label_dim_, label_dim_, labels.cols()) = labels;
}

void ImitationLearner::fit(core::Metrics& metrics) {
  if (size_ == 0) return;
  nn::Mlp<float>& pi = policy_.policy();
  const int batch = static_cast<int>(std::min<long>(hp_.batch_size, size_));
  order_.resize(static_cast<std::size_t>(size_));
  std::iota(order_.begin(), order_.end(), 0L);
  std::shuffle(order_.begin(), order_.end(), rng_);
  cursor_ = 0;
  const Eigen::Map<const Matrix> all_obs(obs_.data(), obs_dim_, size_);
  const Eigen::Map<const Matrix> all_labels(labels_.data(), label_dim_, size_);
  Matrix raw(obs_dim_, batch), obs, target(label_dim_, batch), logp, dout;
  Vector grad(pi.num_params()), weight = Vector::Constant(batch, -1.0f / batch), no_entropy = Vector::Zero(batch);
  std::vector<int> actions(static_cast<std::size_t>(batch));
  nn::Mlp<float>::Cache cache;
  double loss_sum = 0.0, loss = 0.0;
  for (int step = 0; step < hp_.updates_per_round; ++step) {
    if (cursor_ + batch > size_) {  // a new epoch
      std::shuffle(order_.begin(), order_.end(), rng_);
      cursor_ = 0;
    }
    for (int j = 0; j < batch; ++j) {
      const long s = order_[static_cast<std::size_t>(cursor_ + j)];
      raw.col(j) = all_obs.col(s);
      target.col(j) = all_labels.col(s);
    }
    cursor_ += batch;
    policy_.normalizer().normalize(raw, obs);
    const Matrix& out = pi.forward(obs, cache);
    if (discrete_) {
      nn::log_softmax<float>(out, logp);
      for (int j = 0; j < batch; ++j) actions[j] = static_cast<int>(target(0, j));
      loss = -nn::categorical_log_prob<float>(logp, actions).mean();
      nn::categorical_grad<float>(logp, actions, weight, no_entropy, dout);  // d(-mean log p)/dlogits
    } else {
      const Matrix diff = out - target;
      loss = diff.squaredNorm() / batch;
      dout = (2.0f / batch) * diff;
    }
    grad.setZero();
    pi.backward(cache, dout, grad);
    if (hp_.max_grad_norm > 0) nn::clip_grad_norm(grad, hp_.max_grad_norm);
    optimizer_.step(pi.params(), grad);
    loss_sum += loss;
  }
  core::set_metric(metrics, "train/loss", loss_sum / hp_.updates_per_round);
  core::set_metric(metrics, "train/final_loss", loss);
  core::set_metric(metrics, "train/samples", static_cast<double>(size_));
}

Eigen::VectorXd ImitationLearner::squared_error(const Eigen::Ref<const Eigen::MatrixXf>& obs,
                                                const Eigen::Ref<const Eigen::MatrixXf>& labels) {
  if (discrete_ || obs.cols() == 0) return {};
  if (obs.rows() != obs_dim_ || labels.rows() != label_dim_ || obs.cols() != labels.cols()) {
    throw std::invalid_argument("imitation: squared_error on mismatched observations and labels");
  }
  std::vector<int> unused;
  Matrix actions;
  policy_.act_deterministic(obs, unused, actions);
  return ((actions - labels).array().square().rowwise().mean()).cast<double>();
}

void ImitationLearner::save_state(core::io::Writer& out) const {
  core::io::write_rng(out, rng_);
  optimizer_.save_state(out);
  out.i64(size_);
  out.floats(obs_);
  out.floats(labels_);
}

void ImitationLearner::load_state(core::io::Reader& in) {
  const std::mt19937_64 rng = core::io::read_rng(in, "imitation generator");
  core::nn::Adam optimizer = optimizer_;
  optimizer.load_state(in);
  const std::int64_t size = in.i64("imitation samples");
  constexpr std::int64_t kMaxSamples = 1L << 26;
  if (size < 0 || size > kMaxSamples) in.fail("imitation samples", std::to_string(size) + " samples");
  std::vector<float> obs = in.floats("imitation observations", static_cast<std::size_t>(size) * obs_dim_);
  std::vector<float> labels = in.floats("imitation labels", static_cast<std::size_t>(size) * label_dim_);
  if (obs.size() != static_cast<std::size_t>(size) * obs_dim_ || labels.size() != static_cast<std::size_t>(size) * label_dim_) {
    in.fail("imitation aggregate", std::to_string(obs.size()) + " observation and " + std::to_string(labels.size()) +
                                       " label values for " + std::to_string(size) + " samples");
  }
  for (float v : obs) {
    if (!std::isfinite(v)) in.fail("imitation observations", "a non-finite value");
  }
  for (float v : labels) {
    if (!std::isfinite(v)) in.fail("imitation labels", "a non-finite value");
  }
  rng_ = rng;
  optimizer_ = std::move(optimizer);
  size_ = size;
  obs_ = std::move(obs);
  labels_ = std::move(labels);
  order_.clear();
  cursor_ = 0;
}

// ---- Through the fleet. ----

ImitationRolloutLearner::ImitationRolloutLearner(core::ActorCritic& policy, ImitationHyperparameters hp,
                                                 std::uint64_t seed)
    : learner_(policy, hp, seed), discrete_(policy.spec().discrete) {}

void ImitationRolloutLearner::learn(const core::Rollout& r, float, core::Metrics& metrics) {
  if (discrete_) {
    labels_.resize(1, r.size());
    for (int n = 0; n < r.size(); ++n) labels_(0, n) = static_cast<float>(r.discrete_actions[static_cast<std::size_t>(n)]);
  } else {
    labels_ = r.continuous_actions;
  }
  try {
    learner_.add(r.obs, labels_);
  } catch (const std::invalid_argument&) {
    ++refused_;
  }
  learner_.fit(metrics);
  core::set_metric(metrics, "train/refused_labels", static_cast<double>(refused_));
}

void ImitationRolloutLearner::save_state(core::io::Writer& out) const {
  write_state_header(out, "imitation", 1);
  out.i64(refused_);
  learner_.save_state(out);
}

void ImitationRolloutLearner::load_state(core::io::Reader& in) {
  read_state_header(in, "imitation", 1);
  const std::int64_t refused = in.i64("imitation refused");
  learner_.load_state(in);
  refused_ = refused;
}

namespace {

class ImitationAlgorithm final : public OnPolicyAlgorithm {
 public:
  ImitationAlgorithm(ImitationHyperparameters hp, core::ActingSpec acting)
      : OnPolicyAlgorithm(acting.rollout_steps, 0.99f), hp_(hp), acting_(std::move(acting)) {}
  std::unique_ptr<RolloutLearner> make_rollout_learner(core::Model& model, const Problem&,
                                                       std::uint64_t seed) const override {
    return std::make_unique<ImitationRolloutLearner>(actor_critic(model), hp_, seed + 1);
  }
  core::ActingSpec acting(const Problem&) const override { return acting_; }
  std::string unsuitable(const Problem& p) const override {
    if (p.network.discrete && acting_.imitation_method == "dart" && acting_.imitation_noise > 1) {
      return "imitation.noise is a probability on a discrete action space (at most 1), not " +
             std::to_string(acting_.imitation_noise);
    }
    return "";
  }

 private:
  ImitationHyperparameters hp_;
  core::ActingSpec acting_;
};

}  // namespace

std::unique_ptr<Algorithm> configure_imitation(core::ConfigNode& s) {
  core::ActingSpec a;
  a.behaviour = "imitation";
  a.imitation_method = s.choice("method", "dagger", {"bc", "dagger", "dart"});
  a.expert = s.text("expert", "mpc");
  if (a.expert.empty()) throw core::ConfigError(s.file() + ": imitation.expert: empty (a controller name or a policy file)");
  a.expert_horizon = static_cast<int>(s.integer("expert_horizon", 0, 0, 100000));
  a.expert_warm_start = s.flag("expert_warm_start", false);
  a.rollout_steps = static_cast<int>(s.integer("n_steps", 50, 1, 1 << 20));
  a.imitation_episode_steps = static_cast<int>(s.integer("episode_steps", 0, 0, 1 << 30));
  a.imitation_beta = s.number("beta", 0.0, 0, 1);
  a.imitation_noise = s.number("noise", 0.5, 0, 1e6);
  ImitationHyperparameters hp;
  hp.learning_rate = static_cast<float>(s.number("learning_rate", hp.learning_rate, 1e-12, 10));
  hp.batch_size = static_cast<int>(s.integer("batch_size", hp.batch_size, 1, 1 << 20));
  hp.updates_per_round = static_cast<int>(s.integer("updates_per_round", hp.updates_per_round, 1, 1 << 24));
  hp.max_grad_norm = static_cast<float>(s.number("max_grad_norm", hp.max_grad_norm, 0, 1e9));
  return std::make_unique<ImitationAlgorithm>(hp, a);
}

}  // namespace ddsrl::learner
