#include "learner/dqn.hpp"

#include <algorithm>
#include <cmath>

#include "core/nn/distributions.hpp"

namespace ddsrl::learner {

namespace nn = core::nn;

Dqn::Dqn(nn::Mlp<float>& q, DqnConfig config)
    : q_(q),
      target_(q),
      config_(config),
      adam_(q.num_params(), {config.learning_rate, 0.9f, 0.999f, config.adam_eps}),
      grad_(q.num_params()) {}

void Dqn::q_values(const nn::Mlp<float>& net, bool dueling, const Eigen::MatrixXf& obs, nn::Mlp<float>::Cache& cache,
                   Eigen::MatrixXf& q) {
  const Eigen::MatrixXf& head = net.forward(obs, cache);
  if (dueling) {
    nn::dueling_q<float>(head, q);
  } else {
    q = head;
  }
}

DqnStats Dqn::update(const std::vector<core::SampledItem>& batch, float progress, std::vector<core::Key>& keys,
                     std::vector<double>& priorities) {
  const DqnConfig& c = config_;
  const int b = static_cast<int>(batch.size());
  const int d = q_.input_size();
  obs_.resize(d, b);
  next_obs_.resize(d, b);
  for (int j = 0; j < b; ++j) {
    obs_.col(j) = Eigen::Map<const Eigen::VectorXf>(batch[j].item.obs.data(), d);
    next_obs_.col(j) = Eigen::Map<const Eigen::VectorXf>(batch[j].item.next_obs.data(), d);
  }

  // Targets: r + discount * Q_target(s', argmax_a Q_online(s', a)) (double DQN), or the
  // target net's max (plain DQN). `discount` is gamma^n, or 0 after termination.
  q_values(target_, c.dueling, next_obs_, next_target_cache_, q_next_target_);
  if (c.double_q) q_values(q_, c.dueling, next_obs_, next_online_cache_, q_next_online_);

  // Importance weights w_i = (N P_i)^-beta / max_j w_j, beta annealed from beta_start to 1.
  const double beta = c.per_beta_start + (1.0 - c.per_beta_start) * std::clamp(progress, 0.0f, 1.0f);
  std::vector<double> weight(b, 1.0);
  double max_w = 0;
  for (int j = 0; j < b; ++j) {
    weight[j] = std::pow(static_cast<double>(batch[j].table_size) * batch[j].probability, -beta);
    max_w = std::max(max_w, weight[j]);
  }
  for (double& w : weight) w /= max_w;

  q_values(q_, c.dueling, obs_, cache_, q_now_);
  dq_.setZero(q_now_.rows(), b);
  keys.resize(b);
  priorities.resize(b);
  DqnStats stats;
  double loss = 0, abs_td = 0, mean_q = 0;
  for (int j = 0; j < b; ++j) {
    const core::Transition& t = batch[j].item;
    const int a = static_cast<int>(t.action[0]);
    Eigen::Index next_a = 0;
    if (c.double_q) {
      q_next_online_.col(j).maxCoeff(&next_a);
    } else {
      q_next_target_.col(j).maxCoeff(&next_a);
    }
    const float target = t.reward + t.discount * q_next_target_(next_a, j);
    const float td = q_now_(a, j) - target;
    const float huber_grad = std::clamp(td, -c.huber_delta, c.huber_delta);
    const float abs = std::abs(td);
    loss += weight[j] * (abs <= c.huber_delta ? 0.5 * td * td : c.huber_delta * (abs - 0.5 * c.huber_delta));
    dq_(a, j) = static_cast<float>(weight[j]) * huber_grad / b;
    keys[j] = batch[j].key;
    priorities[j] = abs + c.priority_epsilon;
    abs_td += abs;
    mean_q += q_now_(a, j);
  }

  grad_.setZero();
  if (c.dueling) {
    nn::dueling_q_backward<float>(dq_, dhead_);
    q_.backward(cache_, dhead_, grad_);
  } else {
    q_.backward(cache_, dq_, grad_);
  }
  nn::clip_grad_norm(grad_, c.max_grad_norm);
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

void Dqn::init_network(core::nn::Mlp<float>& q, double output_gain, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<double> gains(static_cast<std::size_t>(q.layers() - 1), std::sqrt(2.0));
  gains.push_back(output_gain);
  q.init_orthogonal(rng, gains);
}

}  // namespace ddsrl::learner
