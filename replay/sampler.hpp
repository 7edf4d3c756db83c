// Samplers decide which item of a table a sample returns. Each tracks the table's keys (the
// table calls insert/erase/update as items come and go) and answers sample() with a key and
// the probability it had of being chosen (for importance weights).
//
// All operations are O(1) or O(log n) as stated; none allocates once the sampler has seen
// its capacity. Each saves its exact state (save_state: whatever decides which key a sample
// returns, such as the uniform sampler's swap-erase order and the sum tree's slot layout), so
// that a restored sampler answers every later call as the saved one would have. Not
// thread-safe: the Table serializes access.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/io/reader.hpp"
#include "core/io/writer.hpp"
#include "core/transition.hpp"
#include "replay/key_index.hpp"
#include "replay/key_queue.hpp"

namespace ddsrl::replay {

using core::Key;

// The largest priority a table takes. A priority is |TD error| + epsilon of a float network,
// so at most a float's largest value; a larger one is a corrupt message or file, and a few of
// them (near a double's largest) summed the sum tree to infinity: every probability sampled
// after was 0 and the learner refused every batch. Capacity x this bound is finite.
constexpr double kMaxPriority = std::numeric_limits<float>::max();
inline bool valid_priority(double p) { return p >= 0.0 && p <= kMaxPriority; }  // false for NaN

struct Sample {
  Key key = 0;
  double probability = 0.0;
};

class Sampler {
 public:
  virtual ~Sampler() = default;
  // `priority` is used by the prioritized sampler only; it must be valid_priority().
  virtual void insert(Key key, double priority) = 0;
  virtual void erase(Key key) = 0;
  virtual void update(Key key, double priority) = 0;
  // Requires size() > 0.
  virtual Sample sample(std::mt19937_64& rng) = 0;
  virtual std::size_t size() const = 0;
  virtual bool contains(Key key) const = 0;
  virtual std::string name() const = 0;
  // The exact state; load_state() into a new, empty sampler of the same kind and options.
  // load_state() throws core::io::FormatError for a state that is malformed or inconsistent
  // (duplicate keys, a slot out of range, a sampleable slot without a key), so that every key
  // a restored sampler can return is one of its keys.
  virtual void save_state(core::io::Writer& out) const = 0;
  virtual void load_state(core::io::Reader& in) = 0;
};

// Every item equally likely. O(1) insert, erase (swap with the last) and sample.
class UniformSampler final : public Sampler {
 public:
  // window > 0: the keys held at any time lie within `window` consecutive keys (KeyIndex),
  // which finds them without hashing. The same samples either way.
  explicit UniformSampler(std::size_t window = 0) : index_(window) {}
  void insert(Key key, double priority) override;
  void erase(Key key) override;
  void update(Key, double) override {}
  Sample sample(std::mt19937_64& rng) override;
  std::size_t size() const override { return keys_.size(); }
  bool contains(Key key) const override { return index_.contains(key); }
  std::string name() const override { return "uniform"; }
  // u64s keys, in their (swap-erase) order (whatever the window: the same bytes).
  void save_state(core::io::Writer& out) const override;
  void load_state(core::io::Reader& in) override;

 private:
  std::vector<Key> keys_;
  KeyIndex index_;  // key -> its place in keys_
};

// P(i) = p_i^alpha / sum_j p_j^alpha (Schaul et al., 2016), with a sum tree over slots:
// O(log n) insert, erase, update and sample. Freed slots are reused.
class PrioritizedSampler final : public Sampler {
 public:
  // alpha = 0 is uniform, 1 fully proportional. Throws std::invalid_argument outside [0, 1].
  // window: as for UniformSampler.
  explicit PrioritizedSampler(double alpha, std::size_t window = 0);
  void insert(Key key, double priority) override;
  void erase(Key key) override;
  void update(Key key, double priority) override;
  Sample sample(std::mt19937_64& rng) override;
  std::size_t size() const override { return slot_of_.size(); }
  bool contains(Key key) const override { return slot_of_.contains(key); }
  std::string name() const override { return "prioritized"; }
  // f64 max priority, u64 capacity, doubles leaves, u64s key of each slot, u64s free slots (in
  // the order they will be reused). The inner sums are rebuilt: each is always exactly the sum
  // of its two children, so the rebuilt tree is the saved one bit for bit.
  void save_state(core::io::Writer& out) const override;
  void load_state(core::io::Reader& in) override;
  double alpha() const { return alpha_; }
  // The largest priority seen, the default for new items in PER.
  double max_priority() const { return max_priority_; }

 private:
  void set(std::size_t slot, double value);
  void grow();

  double alpha_;
  double max_priority_ = 1.0;
  std::size_t capacity_ = 0;      // leaves
  std::vector<double> tree_;      // 2 * capacity_, tree_[1] the root, leaves at capacity_ + slot
  std::vector<Key> key_at_;       // slot -> key
  std::vector<char> used_;        // slot -> holds a key (the zero-total fallback walks slots)
  std::vector<std::size_t> free_;
  KeyIndex slot_of_;
};

// The oldest item first, for on-policy queues: each sample returns the oldest remaining item
// with probability 1 (the table removes it after its last allowed sample).
class FifoSampler final : public Sampler {
 public:
  void insert(Key key, double priority) override;
  void erase(Key key) override;
  void update(Key, double) override {}
  Sample sample(std::mt19937_64& rng) override;
  std::size_t size() const override { return queue_.size(); }
  bool contains(Key key) const override { return queue_.contains(key); }
  std::string name() const override { return "fifo"; }
  // u64s keys, oldest first.
  void save_state(core::io::Writer& out) const override;
  void load_state(core::io::Reader& in) override;

 private:
  KeyQueue queue_;
};

// "uniform", "prioritized" (with alpha) or "fifo"; throws std::invalid_argument otherwise.
// window > 0 promises what UniformSampler's does (the FIFO sampler ignores it).
std::unique_ptr<Sampler> make_sampler(const std::string& name, double alpha = 0.6, std::size_t window = 0);

}  // namespace ddsrl::replay
