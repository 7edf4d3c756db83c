// `ddsrl actor`: K environments stepped with batched inference, experience published in
// chunks tagged with the policy version (DESIGN.md, "The shape"). New Parameters are swapped
// in between chunks; parameters whose layout does not match the model built from the run's
// config are refused and logged, and the actor keeps its current weights.
//
// On-policy: one chunk is one rollout of n_steps x K steps. The actor then waits for the
// next version, or runs ahead by at most max_policy_lag chunks on the weights it has.
// DQN: raw steps, chunk_steps vector steps per chunk, epsilon-greedy with a linear schedule on
// the fleet's steps (this actor's steps times the number of actors) or, as in Ape-X, a fixed
// epsilon per actor: apex_epsilon ^ (1 + apex_alpha * index / (actors - 1)).
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "core/dds/participant.hpp"
#include "core/node.hpp"
#include "core/policy.hpp"

namespace ddsrl::actor {

struct ActorNodeOptions {
  core::dds::ParticipantOptions dds;
  core::NodeId id;  // role "actor"
  std::string env_id;
  std::vector<std::string> env_options;
  int envs = 1;
  std::uint64_t seed = 1;
  int actors = 1;  // in the fleet (for the epsilon schedule)
  bool on_policy = true;
  // On-policy.
  core::PolicySpec policy;
  int n_steps = 32;
  int max_policy_lag = 0;
  bool scale_rewards = false;
  float reward_gamma = 0.99f;
  // DQN.
  core::nn::MlpSpec q_spec;
  bool dueling = false;
  std::vector<float> obs_scale, obs_offset;  // empty: raw observations
  int chunk_steps = 16;
  float epsilon_start = 1.0f, epsilon_end = 0.05f;
  long epsilon_steps = 10000;  // fleet steps over which epsilon decays
  bool apex = false;
  float apex_epsilon = 0.4f, apex_alpha = 7.0f;
};

class ActorNode {
 public:
  // Creates the environments, the model and the participant. Throws envs::EnvError,
  // DdsError or std::invalid_argument.
  explicit ActorNode(ActorNodeOptions options);
  ~ActorNode();

  // Runs until core::stop_requested() or a "stop" Control. Returns 0.
  int run();

 private:
  struct Loop;
  std::unique_ptr<Loop> loop_;
};

}  // namespace ddsrl::actor
