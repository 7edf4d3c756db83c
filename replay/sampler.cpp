#include "replay/sampler.hpp"

#include <cmath>
#include <span>
#include <stdexcept>

namespace ddsrl::replay {

namespace {
[[noreturn]] void outside_window(const char* sampler, Key key) {
  throw std::logic_error(std::string(sampler) + " sampler: key " + std::to_string(key) +
                         " shares its slot with a held key (keys further apart than the window)");
}
}  // namespace

void UniformSampler::insert(Key key, double) {
  if (!index_.set(key, keys_.size())) outside_window("uniform", key);
  keys_.push_back(key);
}

void UniformSampler::erase(Key key) {
  const std::size_t i = index_.find(key);
  if (i == KeyIndex::npos) return;
  keys_[i] = keys_.back();
  index_.set(keys_[i], i);
  keys_.pop_back();
  index_.erase(key);
}

Sample UniformSampler::sample(std::mt19937_64& rng) {
  std::uniform_int_distribution<std::size_t> pick(0, keys_.size() - 1);
  return {keys_[pick(rng)], 1.0 / static_cast<double>(keys_.size())};
}

PrioritizedSampler::PrioritizedSampler(double alpha, std::size_t window) : alpha_(alpha), slot_of_(window) {
  if (!(alpha >= 0.0 && alpha <= 1.0)) throw std::invalid_argument("prioritized sampler: alpha must be in [0, 1]");
}

void PrioritizedSampler::grow() {
  const std::size_t old = capacity_;
  capacity_ = std::max<std::size_t>(16, capacity_ * 2);
  std::vector<double> leaves(capacity_, 0.0);
  for (std::size_t s = 0; s < old; ++s) leaves[s] = tree_[old + s];
  tree_.assign(2 * capacity_, 0.0);
  for (std::size_t s = 0; s < capacity_; ++s) tree_[capacity_ + s] = leaves[s];
  for (std::size_t i = capacity_ - 1; i >= 1; --i) tree_[i] = tree_[2 * i] + tree_[2 * i + 1];
  key_at_.resize(capacity_, 0);
  used_.resize(capacity_, 0);
  for (std::size_t s = capacity_; s-- > old;) free_.push_back(s);
}

void PrioritizedSampler::set(std::size_t slot, double value) {
  std::size_t i = capacity_ + slot;
  tree_[i] = value;
  for (i /= 2; i >= 1; i /= 2) tree_[i] = tree_[2 * i] + tree_[2 * i + 1];
}

void PrioritizedSampler::insert(Key key, double priority) {
  if (!valid_priority(priority)) throw std::invalid_argument("priority must be in [0, 3.4e38]");
  if (free_.empty()) grow();
  const std::size_t slot = free_.back();
  free_.pop_back();
  if (!slot_of_.set(key, slot)) {
    free_.push_back(slot);
    outside_window("prioritized", key);
  }
  key_at_[slot] = key;
  used_[slot] = 1;
  max_priority_ = std::max(max_priority_, priority);
  set(slot, std::pow(priority, alpha_));
}

void PrioritizedSampler::erase(Key key) {
  const std::size_t slot = slot_of_.find(key);
  if (slot == KeyIndex::npos) return;
  set(slot, 0.0);
  used_[slot] = 0;
  free_.push_back(slot);
  slot_of_.erase(key);
}

void PrioritizedSampler::update(Key key, double priority) {
  if (!valid_priority(priority)) throw std::invalid_argument("priority must be in [0, 3.4e38]");
  const std::size_t slot = slot_of_.find(key);
  if (slot == KeyIndex::npos) return;  // evicted meanwhile: nothing to do
  max_priority_ = std::max(max_priority_, priority);
  set(slot, std::pow(priority, alpha_));
}

Sample PrioritizedSampler::sample(std::mt19937_64& rng) {
  const double total = tree_[1];
  if (!(total > 0.0)) {  // every priority zero: fall back to uniform over live items
    // The pick-th used slot, in slot order: a function of the saved state (a hash map's
    // iteration order is not).
    std::uniform_int_distribution<std::size_t> pick(0, slot_of_.size() - 1);
    std::size_t n = pick(rng), slot = 0;
    for (;; ++slot) {
      if (used_[slot] && n-- == 0) break;
    }
    return {key_at_[slot], 1.0 / static_cast<double>(slot_of_.size())};
  }
  std::uniform_real_distribution<double> u(0.0, total);
  double target = u(rng);
  std::size_t i = 1;
  while (i < capacity_) {
    if (target < tree_[2 * i] || tree_[2 * i + 1] <= 0.0) {
      i = 2 * i;
    } else {
      target -= tree_[2 * i];
      i = 2 * i + 1;
    }
  }
  std::size_t slot = i - capacity_;
  if (tree_[i] <= 0.0) {  // rounding landed on an empty leaf: take the nearest live one
    for (std::size_t s = 0; s < capacity_; ++s) {
      if (tree_[capacity_ + s] > 0.0) {
        slot = s;
        break;
      }
    }
  }
  return {key_at_[slot], tree_[capacity_ + slot] / total};
}

void UniformSampler::save_state(core::io::Writer& out) const { out.u64s(keys_); }

void UniformSampler::load_state(core::io::Reader& in) {
  std::vector<Key> keys = in.u64s("uniform sampler keys", std::size_t(1) << 40);
  KeyIndex index(index_.window());
  index.reserve(keys.size());
  for (std::size_t i = 0; i < keys.size(); ++i) {
    if (!index.fits(keys[i], keys.size()) || index.contains(keys[i]) || !index.set(keys[i], i)) {
      in.fail("uniform sampler keys", "key " + std::to_string(keys[i]) + " twice, or keys further apart than the table's capacity");
    }
  }
  keys_ = std::move(keys);
  index_ = std::move(index);
}

void PrioritizedSampler::save_state(core::io::Writer& out) const {
  out.f64(max_priority_);
  out.u64(capacity_);
  out.doubles(std::span<const double>(tree_).subspan(capacity_, capacity_));
  out.u64s(key_at_);
  std::vector<std::uint64_t> free(free_.begin(), free_.end());
  out.u64s(free);
}

void PrioritizedSampler::load_state(core::io::Reader& in) {
  const double max_priority = in.finite_f64("sum tree max priority");
  if (!valid_priority(max_priority)) in.fail("sum tree max priority", "outside [0, 3.4e38]");
  const std::uint64_t capacity = in.u64("sum tree capacity");
  // grow() makes 0, then 16 * 2^k leaves; a leaf takes at least 16 bytes of the file.
  bool valid = capacity == 0 || (capacity >= 16 && (capacity & (capacity - 1)) == 0);
  if (!valid || capacity > in.remaining() / 16) {
    in.fail("sum tree capacity", std::to_string(capacity) + " leaves (0 or 16 * 2^k, within the bytes left)");
  }
  const std::size_t n = static_cast<std::size_t>(capacity);
  std::vector<double> tree(2 * n, 0.0);
  in.doubles_into("sum tree leaves", std::span<double>(tree).subspan(n, n));
  std::vector<Key> key_at(n);
  if (in.count("sum tree slot keys", 8, n) != n) in.fail("sum tree slot keys", "one key per slot expected");
  in.values<Key>("sum tree slot keys", key_at);
  const std::vector<std::uint64_t> free = in.u64s("sum tree free slots", n);
  std::vector<char> used(n, 1);
  for (std::uint64_t f : free) {
    if (f >= n || !used[f]) in.fail("sum tree free slots", "slot " + std::to_string(f) + " out of range or twice");
    used[f] = 0;
  }
  KeyIndex slot_of(slot_of_.window());
  slot_of.reserve(n - free.size());
  for (std::size_t slot = 0; slot < n; ++slot) {
    const double leaf = tree[n + slot];
    // A leaf is priority^alpha with alpha in [0, 1]: within [0, kMaxPriority] as the priority is.
    if (!valid_priority(leaf) || (!used[slot] && leaf != 0.0)) {
      in.fail("sum tree leaves", "slot " + std::to_string(slot) + ": a weight outside [0, 3.4e38] or orphaned");
    }
    if (used[slot] && (!slot_of.fits(key_at[slot], n - free.size()) || slot_of.contains(key_at[slot]) ||
                       !slot_of.set(key_at[slot], slot))) {
      in.fail("sum tree slot keys", "key " + std::to_string(key_at[slot]) + " in two slots, or keys further apart than the table's capacity");
    }
  }
  for (std::size_t i = n; i-- > 1;) tree[i] = tree[2 * i] + tree[2 * i + 1];
  max_priority_ = max_priority;
  capacity_ = n;
  tree_ = std::move(tree);
  key_at_ = std::move(key_at);
  used_ = std::move(used);
  free_.assign(free.begin(), free.end());
  slot_of_ = std::move(slot_of);
}

void FifoSampler::save_state(core::io::Writer& out) const { out.u64s(queue_.live_in_order()); }

void FifoSampler::load_state(core::io::Reader& in) {
  const std::vector<Key> keys = in.u64s("fifo sampler keys", std::size_t(1) << 40);
  KeyQueue queue;
  for (Key k : keys) {
    if (queue.contains(k)) in.fail("fifo sampler keys", "key " + std::to_string(k) + " twice");
    queue.push(k);
  }
  queue_ = std::move(queue);
}

void FifoSampler::insert(Key key, double) { queue_.push(key); }

void FifoSampler::erase(Key key) { queue_.erase(key); }

Sample FifoSampler::sample(std::mt19937_64&) { return {queue_.oldest(), 1.0}; }

std::unique_ptr<Sampler> make_sampler(const std::string& name, double alpha, std::size_t window) {
  if (name == "uniform") return std::make_unique<UniformSampler>(window);
  if (name == "prioritized") return std::make_unique<PrioritizedSampler>(alpha, window);
  if (name == "fifo") return std::make_unique<FifoSampler>();
  throw std::invalid_argument("unknown sampler '" + name + "' (valid: uniform, prioritized, fifo)");
}

}  // namespace ddsrl::replay
