// Key -> position (an index into a sampler's own arrays), what the samplers need to find the
// item a table erases or updates. Two layouts behind one interface:
//
// - with a window w > 0, the caller promises that the keys held at any time lie within w
//   consecutive keys (a table of capacity w whose items leave only by FIFO eviction: its live
//   keys are always [next - size, next)). Then key % w is a slot no other held key has, and
//   the index is one flat array: no hashing and no node per key, and a FIFO table's inserts
//   and evictions walk it in order;
// - without (w = 0), a hash map, for any keys.
//
// Both answer every call identically for keys that keep the promise. Not thread-safe.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <unordered_map>
#include <vector>

#include "core/transition.hpp"

namespace ddsrl::replay {

using core::Key;

class KeyIndex {
 public:
  static constexpr std::size_t npos = std::numeric_limits<std::size_t>::max();

  explicit KeyIndex(std::size_t window = 0) : window_(window) {}

  std::size_t window() const { return window_; }
  std::size_t size() const { return window_ > 0 ? count_ : map_.size(); }

  // The position of `key`, or npos when it is not held.
  std::size_t find(Key key) const {
    if (window_ == 0) {
      const auto it = map_.find(key);
      return it == map_.end() ? npos : it->second;
    }
    const std::size_t s = static_cast<std::size_t>(key % window_);
    if (s >= slots_.size() || slots_[s].position == npos || slots_[s].key != key) return npos;
    return slots_[s].position;
  }
  bool contains(Key key) const { return find(key) != npos; }

  // Holds `key` at `position` (a new key, or a new position for a held one). Returns false,
  // changing nothing, when the window's slot for `key` holds another key: the caller broke
  // the promise (load_state() reports it as a malformed state).
  bool set(Key key, std::size_t position) {
    if (window_ == 0) {
      map_[key] = position;
      return true;
    }
    const std::size_t s = static_cast<std::size_t>(key % window_);
    // Grown as keys arrive rather than sized to the window up front: a table's capacity may
    // be far above what it ever holds. Amortized, and only until the window is covered.
    if (s >= slots_.size()) slots_.resize(std::min(window_, std::max(s + 1, 2 * slots_.size())));
    Slot& slot = slots_[s];
    if (slot.position != npos && slot.key != key) return false;
    if (slot.position == npos) ++count_;
    slot = {key, position};
    return true;
  }

  // Forgets `key` (nothing when it is not held).
  void erase(Key key) {
    if (window_ == 0) {
      map_.erase(key);
      return;
    }
    const std::size_t s = static_cast<std::size_t>(key % window_);
    if (s >= slots_.size() || slots_[s].position == npos || slots_[s].key != key) return;
    slots_[s].position = npos;
    --count_;
  }

  // For restoring a saved state of `held` keys: false when `key`'s slot lies beyond any that
  // `held` keys keeping the promise can occupy (a table's keys are 1..held while it was never
  // full, else held == window), so that a file's keys cannot make the flat array larger than
  // its own size. Always true without a window.
  bool fits(Key key, std::size_t held) const { return window_ == 0 || key % window_ <= held; }

  void reserve(std::size_t n) {
    if (window_ == 0) map_.reserve(n);
  }

 private:
  struct Slot {
    Key key = 0;
    std::size_t position = npos;  // npos: empty
  };
  std::size_t window_;
  std::vector<Slot> slots_;  // window_ > 0
  std::size_t count_ = 0;
  std::unordered_map<Key, std::size_t> map_;  // window_ == 0
};

}  // namespace ddsrl::replay
