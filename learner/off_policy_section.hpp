// What the config sections of the off-policy actor-critics for continuous actions (sac, td3)
// share: the replay keys dqn's section has too (table, sampler, rate limiter, n-step returns),
// and the actor they broadcast, a core::SquashedPolicy on the problem's action box.
#pragma once

#include <memory>

#include "core/config.hpp"
#include "core/replay_spec.hpp"
#include "core/squashed_policy.hpp"
#include "learner/algorithm.hpp"

namespace ddsrl::learner {

// Reads n_step, buffer_size, learning_starts, sampler, priority_exponent, samples_per_insert
// (default: batch_size, one gradient step per env step as Stable-Baselines3's train_freq 1,
// gradient_steps 1) and error_buffer from `section` (called `name`); `defaults` holds the
// values of absent keys, and gamma and batch_size, which the caller read. Throws
// core::ConfigError naming the key, or when learning could never start (learning_starts above
// buffer_size).
core::ReplaySpec read_replay_section(core::ConfigNode& section, core::ReplaySpec defaults, const char* name);

// The actor for `problem`: its network (policy.hidden, policy.activation), its action box and,
// with `scale_obs`, the map of a bounded observation box onto [-1, 1]. Throws
// std::invalid_argument naming `name`.scale_obs on an unbounded box, and for a discrete space.
std::unique_ptr<core::SquashedPolicy> make_squashed_policy(const Problem& problem, bool stochastic, bool scale_obs,
                                                           const char* name, std::uint64_t seed);

// `action_bias: false` (sac, td3): the actor's mean (the first action_dim outputs of its head)
// has no bias, nor has any hidden layer, so a zero network input maps to the centre of the
// action box, as a linear state feedback a = K s does (a ReLU or tanh network without biases
// maps 0 to 0). For regulation problems (ReactionDiffusion-v0), where any bias is a steady
// offset that the critics' small errors near the origin do not undo. SAC's log std keeps its
// bias. The biases are held at zero rather than removed, so the network and its files stay
// those of core::SquashedPolicy: zero_action_bias() sets them at the learner's construction
// and after every optimizer step (a restored snapshot may bring Adam moments of a run with
// biases), drop_action_bias() zeroes their gradient before it, so Adam's moments of a fresh
// run stay zero there.
void zero_action_bias(core::nn::Mlp<float>& actor, int action_dim);
void drop_action_bias(const core::nn::Mlp<float>& actor, int action_dim, Eigen::VectorXf& grad);

}  // namespace ddsrl::learner
