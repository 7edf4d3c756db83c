// How actors act in their environments and what experience they hand out: what an algorithm
// asks for (learner/algorithm.hpp) and actor/ carries out (actor/behaviour.hpp), so that the
// learner side never includes the actor side nor the other way round.
#pragma once

#include <algorithm>
#include <string>

namespace ddsrl::core {

// A linear epsilon schedule over env steps, as in Stable-Baselines3's DQN.
struct EpsilonSchedule {
  float start = 1.0f, end = 0.05f;
  double steps = 10000;  // env steps over which epsilon goes from start to end

  float at(double env_steps) const {
    const double frac = std::min(1.0, env_steps / std::max(1.0, steps));
    return static_cast<float>(start + frac * (end - start));
  }
};

struct ActingSpec {
  // "rollouts": sample from a stochastic policy, whole T-step rollouts with log-probs and
  //   values (on-policy);
  // "epsilon_greedy": argmax_a Q(s, a), or a uniformly random action with probability
  //   epsilon; raw steps (off-policy).
  // "squashed_gaussian": a sample of a stochastic squashed policy (SAC); raw steps with
  //   actions on the box (off-policy).
  // "gaussian_noise": a deterministic squashed policy's action plus noise, clipped to the box
  //   (TD3); raw steps (off-policy).
  std::string behaviour;
  // rollouts
  int rollout_steps = 32;
  bool scale_rewards = false;  // by the running std of the discounted return (VecNormalize)
  float reward_gamma = 0.99f;
  // epsilon_greedy: the schedule runs on the fleet's steps (an actor's steps times the number
  // of actors), or, as in Ape-X, one fixed epsilon per actor: apex_epsilon^(1 + apex_alpha i/(N-1)).
  EpsilonSchedule epsilon;
  bool apex = false;
  float apex_epsilon = 0.4f, apex_alpha = 7.0f;
  // squashed_gaussian, gaussian_noise: uniformly random actions on the box while the fleet's
  // steps (an actor's steps times the number of actors) are below warmup_steps
  // (Stable-Baselines3's learning_starts).
  long warmup_steps = 0;
  // gaussian_noise: "normal" (independent N(0, noise_std) each step) or "ornstein_uhlenbeck"
  // (x += ou_theta (0 - x) ou_dt + noise_std sqrt(ou_dt) N(0, 1), per env, reset with each
  // episode: Stable-Baselines3's OrnsteinUhlenbeckActionNoise), in [-1, 1] action units.
  std::string noise_type = "normal";
  float noise_std = 0.1f;
  float ou_theta = 0.15f, ou_dt = 0.01f;
  // "imitation": rollouts of rollout_steps per env in which an expert (made by the layer that
  // starts the actor, from `expert`) labels every step; the chunk's action is the label. What
  // acts: the expert ("bc"); in an actor's chunk i (its i-th collect) the expert with
  // probability imitation_beta^i, else the policy's deterministic action ("dagger", chunk 0 the
  // expert's); the expert's action plus Gaussian noise of std imitation_noise per dimension, or
  // for a discrete space a uniformly random action with probability imitation_noise ("dart").
  std::string imitation_method = "dagger";
  std::string expert;           // a controller name or a policy file (experiment/expert.hpp)
  int expert_horizon = 0;       // ilqr, mpc: steps planned (0: the controller's default)
  bool expert_warm_start = false;
  double imitation_beta = 0.0;
  double imitation_noise = 0.0;
  // A collection episode is cut (recorded as truncated, the env restarted) after this many
  // steps; 0: episodes run to their own end. Evaluation episodes are never cut.
  int imitation_episode_steps = 0;
};

}  // namespace ddsrl::core
