#include "actor/behaviour.hpp"

#include <stdexcept>

#include "actor/continuous_explorer.hpp"
#include "actor/epsilon_greedy.hpp"
#include "actor/imitation_collector.hpp"
#include "actor/rollout_collector.hpp"

namespace ddsrl::actor {
namespace {

core::SquashedPolicy& squashed(core::Model& model) {
  auto* policy = dynamic_cast<core::SquashedPolicy*>(&model);
  if (policy == nullptr) throw std::invalid_argument("continuous exploration needs a squashed policy, not " + model.layout().kind);
  return *policy;
}

}  // namespace

std::unique_ptr<Behaviour> make_behaviour(const core::ActingSpec& spec, const ActorPlace& place, envs::VectorEnv& env,
                                          core::Model& model, std::uint64_t seed, const ExpertFactory& expert) {
  // One line per behaviour: what a new action model adds here.
  if (spec.behaviour == "rollouts") {
    auto* policy = dynamic_cast<core::ActorCritic*>(&model);
    if (policy == nullptr) throw std::invalid_argument("rollouts need an actor-critic, not " + model.layout().kind);
    auto collector = std::make_unique<RolloutCollector>(env, *policy, spec.rollout_steps, seed);
    if (spec.scale_rewards) collector->scale_rewards(spec.reward_gamma);
    if (place.learner_keeps_statistics) collector->share_statistics();
    return collector;
  }
  if (spec.behaviour == "epsilon_greedy") {
    auto* q = dynamic_cast<core::QNetwork*>(&model);
    if (q == nullptr) throw std::invalid_argument("epsilon_greedy needs a Q network, not " + model.layout().kind);
    return std::make_unique<EpsilonGreedy>(env, *q, spec, place, seed);
  }
  if (spec.behaviour == "squashed_gaussian") {
    return std::make_unique<ContinuousExplorer>(env, squashed(model), spec, place, ContinuousExplorer::Mode::kSample, seed);
  }
  if (spec.behaviour == "gaussian_noise") {
    return std::make_unique<ContinuousExplorer>(env, squashed(model), spec, place, ContinuousExplorer::Mode::kNoise, seed);
  }
  if (spec.behaviour == "imitation") {
    auto* policy = dynamic_cast<core::ActorCritic*>(&model);
    if (policy == nullptr) throw std::invalid_argument("imitation needs an actor-critic, not " + model.layout().kind);
    if (!expert) throw std::invalid_argument("imitation needs an expert, and none was given to the actor");
    return std::make_unique<ImitationCollector>(env, *policy, spec, expert, seed);
  }
  throw std::invalid_argument("unknown behaviour '" + spec.behaviour +
                              "' (known: rollouts, epsilon_greedy, squashed_gaussian, gaussian_noise, imitation)");
}

}  // namespace ddsrl::actor
