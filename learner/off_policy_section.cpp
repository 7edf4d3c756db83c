#include "learner/off_policy_section.hpp"

#include <stdexcept>
#include <string>

namespace ddsrl::learner {

core::ReplaySpec read_replay_section(core::ConfigNode& q, core::ReplaySpec r, const char* name) {
  r.n_step = static_cast<int>(q.integer("n_step", r.n_step, 1, 1000));
  r.buffer_size = q.integer("buffer_size", r.buffer_size, 1, 1L << 32);
  r.learning_starts = q.integer("learning_starts", r.learning_starts, 1, 1L << 32);
  r.sampler = q.choice("sampler", r.sampler, {"uniform", "prioritized"});
  r.priority_exponent = q.number("priority_exponent", r.priority_exponent, 0, 1);
  r.samples_per_insert = q.number("samples_per_insert", r.batch_size, 1e-6, 1e6);
  r.error_buffer = q.number("error_buffer", r.error_buffer, 0, 1e12);
  if (r.learning_starts > r.buffer_size) {
    throw core::ConfigError(q.file() + ": " + name + ".learning_starts exceeds " + name +
                            ".buffer_size: learning could never start");
  }
  return r;
}

std::unique_ptr<core::SquashedPolicy> make_squashed_policy(const Problem& p, bool stochastic, bool scale_obs,
                                                           const char* name, std::uint64_t seed) {
  if (p.network.discrete) throw std::invalid_argument(std::string("algorithm ") + name + " needs a box action space");
  core::SquashedPolicySpec s;
  s.obs_dim = p.network.obs_dim;
  s.action_dim = p.network.action_dim;
  s.stochastic = stochastic;
  s.hidden = p.network.hidden;
  s.activation = p.network.activation;
  s.action_low = p.action_low;
  s.action_high = p.action_high;
  if (scale_obs) {
    for (std::size_t j = 0; j < p.obs_low.size(); ++j) {
      const double lo = p.obs_low[j], hi = p.obs_high[j];
      if (!(hi - lo < 1e30)) {
        throw std::invalid_argument(std::string(name) + ".scale_obs needs a bounded observation space; dimension " +
                                    std::to_string(j) + " is unbounded");
      }
      s.obs_scale.push_back(static_cast<float>(2.0 / (hi - lo)));
      s.obs_offset.push_back(static_cast<float>(-(hi + lo) / (hi - lo)));
    }
  }
  return std::make_unique<core::SquashedPolicy>(std::move(s), seed);
}

void zero_action_bias(core::nn::Mlp<float>& actor, int action_dim) {
  const int head = actor.layers() - 1;
  for (int l = 0; l < head; ++l) actor.bias(l).setZero();
  actor.bias(head).head(action_dim).setZero();
}

void drop_action_bias(const core::nn::Mlp<float>& actor, int action_dim, Eigen::VectorXf& grad) {
  const int head = actor.layers() - 1;
  for (int l = 0; l < head; ++l) grad.segment(actor.bias_offset(l), actor.spec().sizes[l + 1]).setZero();
  grad.segment(actor.bias_offset(head), action_dim).setZero();
}

}  // namespace ddsrl::learner
