// How an actor acts in its K environments and what experience it hands out, one chunk per
// collect(): the behaviours core::ActingSpec names ("rollouts", "epsilon_greedy",
// "squashed_gaussian", "gaussian_noise"), made by
// make_behaviour(). The actor process (actor/node) and `ddsrl train` both drive one. A
// behaviour steps its VectorEnv with the model it was given; the caller swaps weights into the
// model between chunks. Not thread-safe.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "core/acting_spec.hpp"
#include "core/experience.hpp"
#include "core/metrics.hpp"
#include "core/model.hpp"
#include "envs/vector_env.hpp"

namespace ddsrl::actor {

class Behaviour {
 public:
  virtual ~Behaviour() = default;
  // Steps the environments for one chunk's worth and fills `out`'s sizes and arrays (its
  // header is the caller's).
  virtual void collect(core::ExperienceChunk& out) = 0;
  virtual long env_steps() const = 0;
  virtual long episodes() const = 0;
  // Returns of the most recently finished episodes, newest last (at most 100).
  virtual const std::deque<double>& recent_returns() const = 0;
  // New weights (and statistics) arrived from the learner, with the run's reward-scaling
  // statistics (the discounted return's moments; empty when unused). Behaviours that keep
  // nothing of the learner's but the model ignore it.
  virtual void on_new_parameters(const core::Moments& returns) { (void)returns; }
  // What the behaviour reports about its exploration, with Stable-Baselines3's names
  // ("rollout/exploration_rate": epsilon-greedy's epsilon); none by default.
  virtual core::Metrics metrics() const { return {}; }
};

// Where the actor sits in the fleet, for behaviours that depend on it.
struct ActorPlace {
  std::uint32_t index = 0;  // among the actors
  int actors = 1;           // in the fleet (1 in one process)
  int chunk_steps = 16;     // off-policy: vector steps per chunk
  // A fleet: the learner keeps the run's observation statistics and reward scale; the
  // behaviour acts with the ones it broadcast and reports the moments of what it saw.
  bool learner_keeps_statistics = false;
};

// An expert that labels steps (the "imitation" behaviour): its action for the environment
// `env` in its current state, whose observation is `obs` (a discrete action's index into
// `discrete`, a box action into `continuous`). It may keep state between calls (a warm start).
using Expert = std::function<void(const envs::Env& env, std::span<const float> obs, std::int64_t& discrete,
                                  std::vector<float>& continuous)>;
// Makes one expert per environment of the actor. The actor knows no controller: the layer that
// starts it injects this (experiment/roles.cpp, from core::ActingSpec::expert).
using ExpertFactory = std::function<Expert()>;

// The behaviour `spec` names over `env` (reset here with `seed`) and `model`; both must
// outlive it. `expert` is used by the "imitation" behaviour only. Throws std::invalid_argument
// for an unknown behaviour, a model or environment it cannot drive, or an imitation behaviour
// without an expert.
std::unique_ptr<Behaviour> make_behaviour(const core::ActingSpec& spec, const ActorPlace& place, envs::VectorEnv& env,
                                          core::Model& model, std::uint64_t seed, const ExpertFactory& expert = {});

}  // namespace ddsrl::actor
