// What the policy-gradient algorithms (ppo, a2c, trpo) share as Algorithms: an actor-critic
// (core/policy.hpp) that actors sample from for rollouts of n_steps per env, rewards
// optionally scaled with the algorithm's own discount.
#pragma once

#include "learner/algorithm.hpp"

namespace ddsrl::learner {

class OnPolicyAlgorithm : public Algorithm {
 public:
  OnPolicyAlgorithm(int n_steps, float gamma) : n_steps_(n_steps), gamma_(gamma) {}

  core::ExperienceKind experience() const override { return core::ExperienceKind::kRollouts; }
  float gamma() const override { return gamma_; }
  std::unique_ptr<core::Model> make_model(const Problem& problem, std::uint64_t seed) const override;
  core::ActingSpec acting(const Problem& problem) const override;

 protected:
  // The model as the actor-critic it is; throws std::invalid_argument for another kind.
  static core::ActorCritic& actor_critic(core::Model& model);
  int rollout_steps() const { return n_steps_; }  // n_steps

 private:
  int n_steps_;
  float gamma_;
};

}  // namespace ddsrl::learner
