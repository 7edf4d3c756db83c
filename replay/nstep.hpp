// n-step returns computed on insert, per (actor, env) stream (Sutton and Barto, 7.1; as in
// Rainbow and Ape-X). Each environment step goes in; each transition comes out once its n
// successors are known, or at the episode's end with the steps it has:
//   reward   = r_t + gamma r_{t+1} + ... + gamma^{m-1} r_{t+m-1},   m = min(n, steps to the end)
//   next_obs = the observation after step t+m-1 (the true final observation at an episode end)
//   discount = 0 if the episode terminated within those m steps, else gamma^m
// so truncation still bootstraps and termination never does.
#pragma once

#include <span>
#include <vector>

#include "core/io/reader.hpp"
#include "core/io/writer.hpp"
#include "core/transition.hpp"

namespace ddsrl::replay {

using core::Transition;

class NStepBuilder {
 public:
  // Throws std::invalid_argument for n < 1 or gamma outside [0, 1].
  NStepBuilder(int n, float gamma);

  // One step of this stream: obs, action, reward, the next observation (the final one when
  // the episode ended), and how it ended. Completed transitions are appended to `out`. With
  // `spare`, the step's arrays are those of a transition taken from its back (one no longer
  // needed: an item a full table evicted), so that a stream in its steady state allocates
  // nothing; without, or when it is empty, they are allocated.
  void push(std::span<const float> obs, std::span<const float> action, float reward,
            std::span<const float> next_obs, bool terminated, bool truncated, std::vector<Transition>& out,
            std::vector<Transition>* spare = nullptr);

  // The steps waiting for their successors, exactly: u64 count, then per step floats obs,
  // floats action, f32 reward. load_state() (into a builder of the same n and gamma) throws
  // core::io::FormatError for more than n - 1 steps or malformed data, leaving it unchanged.
  void save_state(core::io::Writer& out) const;
  void load_state(core::io::Reader& in);
  std::size_t pending() const { return count_; }

 private:
  // A step waiting for its successors is the transition it will become: obs, action and its
  // own reward filled in, next_obs's storage kept for when it is emitted.
  Transition& at(std::size_t i) { return ring_[(head_ + i) % ring_.size()]; }
  const Transition& at(std::size_t i) const { return ring_[(head_ + i) % ring_.size()]; }
  void emit_front(std::span<const float> next_obs, bool terminated, std::vector<Transition>& out);

  int n_;
  float gamma_;
  // The steps waiting, oldest first from head_: at most n (a ring, not a deque, so that the
  // stream allocates nothing once its slots have their arrays).
  std::vector<Transition> ring_;
  std::size_t head_ = 0, count_ = 0;
};

}  // namespace ddsrl::replay
