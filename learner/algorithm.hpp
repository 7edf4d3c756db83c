// One algorithm configured for one run, and the registry of every algorithm (DESIGN.md,
// "learner/"). An Algorithm is read from its own config section and declares everything the
// layers around it need, so that nothing in the command line, the launcher or the nodes names
// an algorithm:
//   - what it learns from (rollouts from a queue, or transitions from a sampled table) and,
//     for transitions, the table, rate limiter and n-step returns (replay());
//   - the model its learner trains, its actors run and the evaluation judges (make_model());
//   - its learner (make_rollout_learner() or make_transition_learner());
//   - how its actors act and explore (acting());
//   - defaults for the shared config sections (AlgorithmEntry::defaults).
// Adding an algorithm: a new file in learner/ with its learner, its Algorithm and a configure
// function, and one line in learner/registry.cpp (README, "Adding an algorithm").
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/acting_spec.hpp"
#include "core/config.hpp"
#include "core/experience.hpp"
#include "core/model.hpp"
#include "core/policy.hpp"
#include "core/replay_spec.hpp"
#include "learner/learner.hpp"

namespace ddsrl::learner {

// The run as an algorithm sees it: its spaces and the network the config asks for; no
// environment.
struct Problem {
  core::PolicySpec network;               // obs_dim, discrete and action_dim filled in from the env
  std::vector<float> obs_low, obs_high;   // the observation box (infinite where unbounded)
  std::vector<float> action_low, action_high;  // the action box (empty for a discrete space)
  bool normalize_reward = false;          // policy.normalize_reward
  long total_env_steps = 100000;          // the budget, for schedules
};

class Algorithm {
 public:
  virtual ~Algorithm() = default;

  virtual core::ExperienceKind experience() const = 0;
  // The per-step discount.
  virtual float gamma() const = 0;
  // Why the algorithm cannot run `problem` ("algorithm dqn needs a discrete action space"),
  // or "" when it can.
  virtual std::string unsuitable(const Problem&) const { return ""; }
  // Whether its learner trains a gSDE policy (policy.sde); the run's config is refused otherwise.
  virtual bool supports_sde() const { return false; }

  // The model, initialized from `seed`. Throws std::invalid_argument naming the config key
  // when the problem and the config do not fit (e.g. dqn.scale_obs on an unbounded box).
  virtual std::unique_ptr<core::Model> make_model(const Problem& problem, std::uint64_t seed) const = 0;
  // The learner of `model` (made by make_model(); it must outlive the learner). `seed` is the
  // run's; learners derive their own streams from it. Only the one matching experience() is
  // defined; the other throws std::logic_error.
  virtual std::unique_ptr<RolloutLearner> make_rollout_learner(core::Model& model, const Problem& problem,
                                                               std::uint64_t seed) const;
  virtual std::unique_ptr<TransitionLearner> make_transition_learner(core::Model& model, const Problem& problem,
                                                                     std::uint64_t seed) const;

  // How actors act and explore.
  virtual core::ActingSpec acting(const Problem& problem) const = 0;
  // The replay of a transitions algorithm (undefined for rollouts: throws std::logic_error).
  virtual core::ReplaySpec replay() const;

  // The algorithm as each of `learners` data-parallel learners runs it (fleet.learners,
  // learner/gradient_sync.hpp): every one of them trains on 1/learners of each batch
  // (transitions) or minibatch (rollouts), so that together they make the update one learner
  // makes on the whole. nullptr, with `why` set, when its learner cannot combine updates
  // (set_gradient_sync) or a size does not divide; `why` names the config key.
  virtual std::shared_ptr<const Algorithm> data_parallel_part(int learners, std::string& why) const {
    (void)learners;
    why = "its learner cannot combine its updates with other learners' (data-parallel learners: dqn, ppo)";
    return nullptr;
  }
};

// What an algorithm sets in the shared sections when the config does not.
struct AlgorithmDefaults {
  std::vector<long> hidden = {64, 64};  // policy.hidden
  std::string activation = "tanh";      // policy.activation
  int publish_every = 1;                // fleet.publish_every: updates between Parameters
  int inflight = 2;                     // fleet.inflight: sample requests kept outstanding
};

struct AlgorithmEntry {
  std::string name;     // the config's `algorithm:` and the name of its section
  std::string summary;  // one line for listings
  AlgorithmDefaults defaults;
  // Reads the algorithm's section (strictly, see core/config.hpp; absent keys keep their
  // defaults). Throws core::ConfigError naming the file, line and key.
  std::function<std::unique_ptr<Algorithm>(core::ConfigNode& section)> configure;
};

// Every algorithm, in the order listings show them.
const std::vector<AlgorithmEntry>& algorithms();
// The entry called `name`; throws std::invalid_argument listing the known names.
const AlgorithmEntry& find_algorithm(const std::string& name);
std::vector<std::string> algorithm_names();

}  // namespace ddsrl::learner
