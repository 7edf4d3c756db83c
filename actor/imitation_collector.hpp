// The actor side of imitation learning through the fleet (the "imitation" behaviour; the
// learner side is learner/imitation.hpp): each collect() steps the K environments T times;
// at every step an expert (one per environment, injected: actor/behaviour.hpp) labels the
// state, and what is executed is, per core::ActingSpec::imitation_method:
//   bc:     the expert's action;
//   dagger: in the actor's chunk i (its i-th collect, one per policy version with
//           fleet.max_policy_lag 0), the expert's action with probability beta^i per step, else
//           the policy's deterministic action (Ross, Gordon and Bagnell 2011; chunk 0 is the
//           expert's, beta 0 the learner alone after it);
//   dart:   the expert's action plus N(0, noise^2) per dimension, clipped to the box; for a
//           discrete space a uniformly random action with probability noise (Laskey et al.
//           2017, with a fixed noise: the adaptive one needs the learner's error, which
//           `ddsrl imitate` has and the actors do not).
// With spec.imitation_episode_steps > 0 an env whose episode reaches that many steps is
// restarted (VectorEnv::restart) and the step recorded as truncated: as `ddsrl imitate`'s
// rollout_steps, it keeps labels coming from the start of episodes, where a policy that
// balances spends a small part of a 1000-step episode.
// The chunk is an on-policy one (the replay's queue carries it to the learner): raw
// observations, the expert's labels as actions (box labels clipped to the box), the env's
// rewards and episode ends; log_prob, value and the bootstrap values are 0 (no learner reads
// them). Not thread-safe.
#pragma once

#include <deque>
#include <random>
#include <vector>

#include "actor/behaviour.hpp"
#include "core/policy.hpp"
#include "core/rollout.hpp"
#include "envs/vector_env.hpp"

namespace ddsrl::actor {

class ImitationCollector final : public Behaviour {
 public:
  // `env` and `policy` must outlive the collector; env.reset() is called here with `seed`.
  // Throws std::invalid_argument for a policy that does not fit `env`, a rollout below one step,
  // an unknown method, or a beta or noise outside [0, 1] (a discrete DART noise) or below 0.
  ImitationCollector(envs::VectorEnv& env, core::ActorCritic& policy, const core::ActingSpec& spec,
                     const ExpertFactory& expert, std::uint64_t seed);

  // Steps every env spec.rollout_steps times and fills `out` (labels as the actions).
  void collect(core::Rollout& out);
  void collect(core::ExperienceChunk& out) override;

  long env_steps() const override { return env_steps_; }
  long episodes() const override { return episodes_; }
  const std::deque<double>& recent_returns() const override { return recent_returns_; }
  // "imitation/expert_fraction": of the last chunk's steps, those the expert's action drove.
  core::Metrics metrics() const override;
  // Chunks collected so far: the DAgger round of the next one.
  long rounds() const { return rounds_; }

 private:
  envs::VectorEnv& env_;
  core::ActorCritic& policy_;
  core::ActingSpec spec_;
  std::vector<Expert> experts_;
  std::mt19937_64 rng_;
  long env_steps_ = 0, episodes_ = 0, rounds_ = 0;
  double expert_fraction_ = 0;
  std::deque<double> recent_returns_;
  core::Rollout rollout_;
  // Scratch, reused across steps.
  std::vector<int> learner_discrete_;
  Eigen::MatrixXf learner_continuous_;
  std::vector<std::int32_t> act_discrete_;
  std::vector<float> act_continuous_, label_;
};

}  // namespace ddsrl::actor
