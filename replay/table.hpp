// A replay Table (Reverb's vocabulary): storage plus a sampler (which item a sample returns),
// a remover (which item a full table evicts: FIFO) and a rate limiter (when inserts and
// samples may proceed). The limits are enforced here: capacity on insert, the rate limiter on
// both, and max_times_sampled after each sample (1 makes an on-policy queue).
//
// Thread-safe: every method takes the table's lock. The try_ methods never block; insert()
// and sample() wait for the rate limiter with a deadline and return false when it passes.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <iosfwd>
#include <unordered_map>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <vector>

#include "core/io/reader.hpp"
#include "core/io/writer.hpp"
#include "core/transition.hpp"
#include "replay/rate_limiter.hpp"
#include "replay/remover.hpp"
#include "replay/sampler.hpp"

namespace ddsrl::replay {

using core::SampledItem;
using core::Transition;

struct TableOptions {
  std::string name = "replay";
  std::size_t capacity = 100000;
  std::string sampler = "uniform";  // uniform | prioritized | fifo
  double priority_exponent = 0.6;   // alpha, for the prioritized sampler
  int max_times_sampled = 0;        // remove an item after this many samples; 0 = never
  RateLimiterOptions rate_limiter;
  std::uint64_t seed = 0;

  bool operator==(const TableOptions&) const = default;
};

class Table {
 public:
  // Throws std::invalid_argument on a configuration that could deadlock (see RateLimiter;
  // also samples_per_insert above max_times_sampled, or min_size_to_sample above capacity).
  explicit Table(TableOptions options);

  // Inserts with `priority` (prioritized sampler; < 0 means "the largest seen so far", the PER
  // rule for new items), evicting the oldest item when full. Returns false, inserting nothing,
  // when the rate limiter does not allow an insert now. Throws std::invalid_argument on a
  // priority above kMaxPriority (replay/sampler.hpp) or NaN.
  bool try_insert(Transition item, double priority = -1.0, Key* key = nullptr);
  // The same, moving `item` into the table only when it inserts: a refused item is left as it
  // was, so a caller that must retry later needs no copy. An insert into a full table leaves
  // in `item` the evicted item (its arrays, for the caller to reuse rather than allocate new
  // ones); any other insert leaves `item` moved-from.
  bool try_move_in(Transition& item, double priority = -1.0, Key* key = nullptr);
  // Appends `count` samples to `out` and returns true, or appends nothing and returns false
  // when the rate limiter does not allow `count` samples now, or (with max_times_sampled)
  // the items have fewer samples left than that: a batch is all or nothing.
  bool try_sample(std::size_t count, std::vector<SampledItem>& out);
  // The same, waiting up to `timeout` for the rate limiter.
  bool insert(Transition item, double priority, std::chrono::milliseconds timeout);
  bool sample(std::size_t count, std::vector<SampledItem>& out, std::chrono::milliseconds timeout);

  // New priorities for keys (ignored for keys already evicted). Throws std::invalid_argument,
  // changing nothing, on a priority outside [0, kMaxPriority] (replay/sampler.hpp) or NaN.
  void update_priorities(const std::vector<Key>& keys, const std::vector<double>& priorities);

  std::size_t size() const;
  std::int64_t inserts() const;
  std::int64_t samples() const;
  const TableOptions& options() const { return options_; }

  // The table exactly (replay/table_snapshot.cpp has the layout): its options, its items
  // with their priorities and sample counts, the sampler's state (the uniform sampler's key
  // order, the sum tree's slots and free list), the rate limiter's counters, the next key, the
  // largest priority, the samples left and the generator. A table load()ed from it returns
  // from every later call what the saved one would have, after any evictions and priority
  // updates: the same samples, keys and probabilities. load() checks every count against the
  // bytes left before allocating and the state for consistency (every key the sampler can
  // return is an item); it throws core::io::FormatError naming the field. The caller compares
  // options() with its config when the table must be the configured one. save() holds the
  // table's lock: inserts and samples wait while it runs.
  void save(core::io::Writer& out) const;
  static std::unique_ptr<Table> load(core::io::Reader& in);
  // A whole snapshot file (kind "replay", the table as section "table.<name>") to `out`, for
  // `ddsrl control checkpoint`.
  void save(std::ostream& out) const;

  // For tests: a table that keeps its items in the general layout (a hash map and a FIFO
  // remover) whatever its options, to hold the ring against (see items_ below).
  static std::unique_ptr<Table> hashed_for_testing(TableOptions options);

 private:
  struct Stored {
    Transition item;
    double priority;
    int times_sampled;
  };
  bool insert_locked(Transition& item, double priority, Key* key);
  bool can_sample_locked(std::size_t count) const;
  void sample_locked(std::size_t count, std::vector<SampledItem>& out);
  void erase_locked(Key key);
  // What erase_locked() does but for the item itself (the sampler, the remover, the samples
  // left): the caller takes the item's node out of items_.
  void forget_locked(Key key);
  // The item under `key`, or nullptr when it is not (or no longer) held.
  Stored* find_locked(Key key);
  std::size_t size_locked() const { return ring_mode_ ? ring_.size() : items_.size(); }

  TableOptions options_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  // Sized for min(capacity, reserve) items up front; `ring`: the ring layout (ring_mode_).
  Table(TableOptions options, std::size_t reserve, bool ring);
  // Without max_times_sampled only FIFO eviction removes items, so the live keys are always
  // the consecutive [next_key_ - size, next_key_): the items are a ring in key order (ring_,
  // the oldest at ring_head_ once full) found by their distance from the oldest key, eviction
  // needs no remover, and the sampler indexes keys in a flat window of the capacity
  // (replay/key_index.hpp). The three hash maps per insert and eviction (and their rehashing
  // while the table filled) were the largest part of the replay's own work per chunk (README,
  // "What each profile moves": about 10% more chunks/s without them). With
  // max_times_sampled, an item sampled its last time leaves a gap anywhere: items_ (a hash map)
  // and remover_. Both layouts give the same results and snapshot bytes.
  bool ring_mode_;
  std::unique_ptr<Sampler> sampler_;
  FifoRemover remover_;  // !ring_mode_
  RateLimiter limiter_;

  std::vector<Stored> ring_;  // ring_mode_: at most capacity, in key order from ring_head_
  std::size_t ring_head_ = 0;
  std::unordered_map<Key, Stored> items_;  // !ring_mode_; snapshots write them in key order
  Key next_key_ = 1;
  std::int64_t samples_left_ = 0;  // with max_times_sampled: samples the live items can still give
  double max_priority_ = 1.0;
  std::mt19937_64 rng_;
};

}  // namespace ddsrl::replay
