// The algorithm registry: one line per algorithm (see learner/algorithm.hpp).
#include <stdexcept>

#include "learner/a2c.hpp"
#include "learner/algorithm.hpp"
#include "learner/dqn.hpp"
#include "learner/imitation.hpp"
#include "learner/ppo.hpp"
#include "learner/reinforce.hpp"
#include "learner/sac.hpp"
#include "learner/td3.hpp"
#include "learner/trpo.hpp"

namespace ddsrl::learner {

const std::vector<AlgorithmEntry>& algorithms() {
  static const std::vector<AlgorithmEntry> entries = {
      {"ppo", "Proximal Policy Optimization (clipped surrogate, GAE)", {{64, 64}, "tanh", 1, 2}, configure_ppo},
      {"a2c", "synchronous advantage actor-critic", {{64, 64}, "tanh", 1, 2}, configure_a2c},
      {"trpo", "Trust Region Policy Optimization (natural gradient, KL line search)", {{64, 64}, "tanh", 1, 2},
       configure_trpo},
      {"dqn", "deep Q-learning (double, n-step, prioritized, dueling)", {{256, 256}, "relu", 10, 4}, configure_dqn},
      {"sac", "Soft Actor-Critic (twin critics, squashed Gaussian, learned temperature)", {{256, 256}, "relu", 10, 4},
       configure_sac},
      {"td3", "Twin Delayed DDPG (twin critics, target smoothing, delayed actor)", {{400, 300}, "relu", 10, 4},
       configure_td3},
      {"reinforce", "REINFORCE with a learned baseline (Monte-Carlo returns)", {{64, 64}, "tanh", 1, 2},
       configure_reinforce},
      {"imitation", "imitation of an expert: behaviour cloning, DAgger, DART (the actors label)", {{64, 64}, "tanh", 1, 2},
       configure_imitation},
  };
  return entries;
}

const AlgorithmEntry& find_algorithm(const std::string& name) {
  for (const AlgorithmEntry& e : algorithms()) {
    if (e.name == name) return e;
  }
  std::string known;
  for (const std::string& n : algorithm_names()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown algorithm '" + name + "' (known: " + known + ")");
}

std::vector<std::string> algorithm_names() {
  std::vector<std::string> names;
  for (const AlgorithmEntry& e : algorithms()) names.push_back(e.name);
  return names;
}

std::unique_ptr<RolloutLearner> Algorithm::make_rollout_learner(core::Model&, const Problem&, std::uint64_t) const {
  throw std::logic_error("this algorithm learns from transitions, not rollouts");
}

std::unique_ptr<TransitionLearner> Algorithm::make_transition_learner(core::Model&, const Problem&,
                                                                      std::uint64_t) const {
  throw std::logic_error("this algorithm learns from rollouts, not transitions");
}

core::ReplaySpec Algorithm::replay() const { throw std::logic_error("an on-policy algorithm has no replay table"); }

}  // namespace ddsrl::learner
