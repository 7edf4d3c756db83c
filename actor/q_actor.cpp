#include "actor/q_actor.hpp"

#include <stdexcept>

#include "core/nn/distributions.hpp"

namespace ddsrl::actor {

QActor::QActor(envs::VectorEnv& env, const core::nn::Mlp<float>& q, bool dueling, std::uint64_t seed)
    : env_(env), q_(q), dueling_(dueling), rng_(seed) {
  if (!env.spec().action_space.is_discrete()) {
    throw std::invalid_argument(env.spec().id + ": Q-learning needs a discrete action space");
  }
  const int actions = env.spec().action_space.n;
  if (q.input_size() != env.obs_dim() || q.output_size() != actions + (dueling ? 1 : 0)) {
    throw std::invalid_argument("Q network does not fit environment " + env.spec().id);
  }
  env_.reset(seed);
}

void QActor::set_obs_transform(std::vector<float> scale, std::vector<float> offset) {
  if (static_cast<int>(scale.size()) != env_.obs_dim() || offset.size() != scale.size()) {
    throw std::invalid_argument("observation transform has the wrong size");
  }
  scale_ = Eigen::Map<const Eigen::VectorXf>(scale.data(), static_cast<Eigen::Index>(scale.size()));
  offset_ = Eigen::Map<const Eigen::VectorXf>(offset.data(), static_cast<Eigen::Index>(offset.size()));
}

void QActor::step(float epsilon, std::vector<core::EnvStep>& out) {
  const int k = env_.size(), d = env_.obs_dim(), n_actions = env_.spec().action_space.n;
  obs_ = Eigen::Map<const Eigen::MatrixXf>(env_.obs().data(), d, k);
  if (scale_.size() > 0) obs_ = (obs_.array().colwise() * scale_.array()).colwise() + offset_.array();
  const Eigen::MatrixXf& head = q_.forward(obs_, cache_);
  if (dueling_) {
    core::nn::dueling_q<float>(head, q_values_);
  } else {
    q_values_ = head;
  }
  std::uniform_real_distribution<float> coin(0.0f, 1.0f);
  std::uniform_int_distribution<int> any(0, n_actions - 1);
  actions_.resize(static_cast<std::size_t>(k));
  for (int i = 0; i < k; ++i) {
    if (coin(rng_) < epsilon) {
      actions_[i] = any(rng_);
    } else {
      Eigen::Index best = 0;
      q_values_.col(i).maxCoeff(&best);
      actions_[i] = static_cast<std::int32_t>(best);
    }
  }
  env_.step(std::span<const std::int32_t>(actions_));
  out.resize(static_cast<std::size_t>(k));
  for (int i = 0; i < k; ++i) {
    const bool done = env_.done(i);
    const float* next = done ? env_.final_obs().data() + static_cast<std::size_t>(i) * d
                             : env_.obs().data() + static_cast<std::size_t>(i) * d;
    core::EnvStep& s = out[i];
    s.stream = i;
    s.obs.assign(obs_.col(i).data(), obs_.col(i).data() + d);
    s.action = static_cast<float>(actions_[i]);
    s.reward = env_.rewards()[i];
    s.next_obs.assign(next, next + d);
    if (scale_.size() > 0) {
      for (int j = 0; j < d; ++j) s.next_obs[j] = s.next_obs[j] * scale_[j] + offset_[j];
    }
    s.terminated = env_.terminated()[i] != 0;
    s.truncated = env_.truncated()[i] != 0 && !s.terminated;
    if (done) {
      ++episodes_;
      recent_returns_.push_back(env_.episode_return()[i]);
      if (recent_returns_.size() > 100) recent_returns_.pop_front();
    }
  }
  env_steps_ += k;
}

}  // namespace ddsrl::actor
