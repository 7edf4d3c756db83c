// The two shapes of learner: what the drivers (experiment/train in one process,
// learner/node over DDS) feed experience to. A learner trains its model (core::Model, which
// the algorithm made and the driver publishes) in place; it knows nothing of DDS, of
// environments or of where the experience came from. Not thread-safe.
//
// State: a learner's save_state() writes everything its next update reads besides the model
// (which the driver saves itself, core::write_model) and the experience: optimizer moments
// and step counts, target networks, random generators, update counters. load_state() into a
// learner made the same way (the same algorithm config, a model of the same layout restored
// from the same snapshot) makes every following update bit-identical to the one the saved
// learner would have made. A state begins with write_state_header() (the algorithm's name and
// the version of its layout); load_state() throws core::io::FormatError naming the field for a
// state of another algorithm, version, size or config, and leaves the learner unchanged
// then (decode into new objects, then commit). Every learner implements both: a learner that
// cannot be restored exactly cannot survive a restart (tests/learner/learner_state_test.cpp
// checks each algorithm).
#pragma once

#include <cstdint>
#include <initializer_list>
#include <random>
#include <string_view>
#include <vector>

#include "core/io/reader.hpp"
#include "core/io/writer.hpp"
#include "core/metrics.hpp"
#include "core/nn/optimizer.hpp"
#include "core/rollout.hpp"
#include "core/transition.hpp"

namespace ddsrl::learner {

class GradientSync;  // learner/gradient_sync.hpp

// On-policy: one update per rollout (or per rollouts of several actors side by side).
class RolloutLearner {
 public:
  virtual ~RolloutLearner() = default;
  // One update on `rollout`. progress_remaining goes from 1 (start of the budget) to 0 and
  // scales the annealed rates. Sets the update's metrics in `metrics`.
  virtual void learn(const core::Rollout& rollout, float progress_remaining, core::Metrics& metrics) = 0;
  // Data-parallel learners (learner/gradient_sync.hpp): from now on every update combines its
  // gradient and batch statistics through `sync` (which must outlive the learner; nullptr:
  // alone, the default). Returns false, changing nothing, when the algorithm cannot train so.
  virtual bool set_gradient_sync(GradientSync* sync) { return sync == nullptr; }
  // See "State" above.
  virtual void save_state(core::io::Writer& out) const = 0;
  virtual void load_state(core::io::Reader& in) = 0;
};

// Off-policy: one gradient step per sampled batch.
class TransitionLearner {
 public:
  virtual ~TransitionLearner() = default;
  // One gradient step on `batch`; progress in [0, 1] is the fraction of the budget done (it
  // anneals importance weights). Writes one new priority per batch.keys entry, in order, to
  // `priorities` (for prioritized tables) and sets the step's metrics in `metrics`.
  virtual void learn(const core::TransitionBatch& batch, float progress, std::vector<double>& priorities,
                     core::Metrics& metrics) = 0;
  // As RolloutLearner::set_gradient_sync().
  virtual bool set_gradient_sync(GradientSync* sync) { return sync == nullptr; }
  // See "State" above.
  virtual void save_state(core::io::Writer& out) const = 0;
  virtual void load_state(core::io::Reader& in) = 0;
};

// What every learner state begins with: string algorithm, u32 version of its layout.
void write_state_header(core::io::Writer& out, std::string_view algorithm, std::uint32_t version);
// Throws core::io::FormatError when the state is another algorithm's or another version's.
void read_state_header(core::io::Reader& in, std::string_view algorithm, std::uint32_t version);

// The whole state of a learner that is a generator and Adam optimizers (PPO, REINFORCE): the
// header, the generator, each optimizer in order. read_adam_state() decodes everything before it
// changes `rng` or any optimizer, so a refused state (core::io::FormatError) leaves them as
// they were.
void write_adam_state(core::io::Writer& out, std::string_view algorithm, std::uint32_t version,
                      const std::mt19937_64& rng, std::initializer_list<const core::nn::Adam*> optimizers);
void read_adam_state(core::io::Reader& in, std::string_view algorithm, std::uint32_t version, std::mt19937_64& rng,
                     std::initializer_list<core::nn::Adam*> optimizers);

}  // namespace ddsrl::learner
