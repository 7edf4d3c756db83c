#include "replay/table.hpp"

#include <algorithm>

#include <cmath>
#include <stdexcept>

namespace ddsrl::replay {

namespace {
const TableOptions& checked(const TableOptions& o) {
  if (o.capacity < 1) throw std::invalid_argument("table " + o.name + ": capacity must be >= 1");
  if (static_cast<std::size_t>(o.rate_limiter.min_size_to_sample) > o.capacity) {
    throw std::invalid_argument("table " + o.name + ": min_size_to_sample exceeds capacity, sampling could never start");
  }
  if (o.max_times_sampled < 0) throw std::invalid_argument("table " + o.name + ": max_times_sampled must be >= 0");
  if (o.max_times_sampled > 0 && o.rate_limiter.samples_per_insert > o.max_times_sampled) {
    throw std::invalid_argument("table " + o.name +
                                ": samples_per_insert above max_times_sampled could deadlock (items run out)");
  }
  return o;
}
}  // namespace

Table::Table(TableOptions options) : Table(std::move(options), 1 << 20, true) {}

Table::Table(TableOptions options, std::size_t reserve, bool ring)
    : options_(checked(options)),
      ring_mode_(ring && options_.max_times_sampled == 0),
      sampler_(make_sampler(options_.sampler, options_.priority_exponent, ring_mode_ ? options_.capacity : 0)),
      limiter_(options_.rate_limiter),
      rng_(options_.seed) {
  // Sized up front: a growing array would move (and a hash table rehash, and fault pages in)
  // on the insert path.
  if (ring_mode_) {
    ring_.reserve(std::min<std::size_t>(options_.capacity, reserve));
  } else {
    items_.reserve(std::min<std::size_t>(options_.capacity, reserve));
  }
}

std::unique_ptr<Table> Table::hashed_for_testing(TableOptions options) {
  return std::unique_ptr<Table>(new Table(std::move(options), 1 << 20, false));
}

Table::Stored* Table::find_locked(Key key) {
  if (!ring_mode_) {
    const auto it = items_.find(key);
    return it == items_.end() ? nullptr : &it->second;
  }
  const Key oldest = next_key_ - ring_.size();
  if (key < oldest || key >= next_key_) return nullptr;
  return &ring_[(ring_head_ + static_cast<std::size_t>(key - oldest)) % ring_.size()];
}

bool Table::insert_locked(Transition& item, double priority, Key* key) {
  if (!limiter_.can_insert()) return false;
  if (priority < 0) priority = max_priority_;
  if (!valid_priority(priority)) throw std::invalid_argument("table " + options_.name + ": priority must be in [0, 3.4e38]");
  const Key k = next_key_++;
  if (ring_mode_) {
    if (ring_.size() < options_.capacity) {
      ring_.push_back(Stored{std::move(item), priority, 0});
    } else {
      // The oldest key is k - capacity, at the head; its slot and arrays are reused as below.
      sampler_->erase(k - options_.capacity);
      Stored& slot = ring_[ring_head_];
      std::swap(slot.item, item);
      slot.priority = priority;
      slot.times_sampled = 0;
      if (++ring_head_ == ring_.size()) ring_head_ = 0;
    }
  } else if (items_.size() >= options_.capacity) {
    // The evicted item's node and arrays are reused: the new item goes into the node, the
    // evicted one's arrays back to the caller (no allocation on the insert path of a full table).
    const Key victim = remover_.victim();
    forget_locked(victim);
    auto node = items_.extract(victim);
    node.key() = k;
    std::swap(node.mapped().item, item);
    node.mapped().priority = priority;
    node.mapped().times_sampled = 0;
    items_.insert(std::move(node));
  } else {
    items_.emplace(k, Stored{std::move(item), priority, 0});
  }
  max_priority_ = std::max(max_priority_, priority);
  sampler_->insert(k, priority);
  if (!ring_mode_) remover_.insert(k);
  samples_left_ += options_.max_times_sampled;
  limiter_.inserted();
  if (key != nullptr) *key = k;
  return true;
}

// Hash layout only: in the ring nothing is erased but by eviction (insert_locked).
void Table::forget_locked(Key key) {
  if (options_.max_times_sampled > 0) {
    const auto it = items_.find(key);
    if (it != items_.end()) samples_left_ -= options_.max_times_sampled - it->second.times_sampled;
  }
  sampler_->erase(key);
  remover_.erase(key);
}

void Table::erase_locked(Key key) {
  forget_locked(key);
  items_.erase(key);
}

bool Table::can_sample_locked(std::size_t count) const {
  if (options_.max_times_sampled > 0 && samples_left_ < static_cast<std::int64_t>(count)) return false;
  return limiter_.can_sample(static_cast<std::int64_t>(size_locked()), static_cast<std::int64_t>(count));
}

void Table::sample_locked(std::size_t count, std::vector<SampledItem>& out) {
  for (std::size_t n = 0; n < count && size_locked() > 0; ++n) {
    const Sample s = sampler_->sample(rng_);
    Stored& stored = *find_locked(s.key);
    out.push_back({s.key, s.probability, static_cast<std::int64_t>(size_locked()), stored.item});
    limiter_.sampled();
    if (options_.max_times_sampled > 0) {
      --samples_left_;
      if (++stored.times_sampled >= options_.max_times_sampled) erase_locked(s.key);
    }
  }
}

bool Table::try_insert(Transition item, double priority, Key* key) { return try_move_in(item, priority, key); }

bool Table::try_move_in(Transition& item, double priority, Key* key) {
  bool done;
  {
    std::lock_guard lock(mutex_);
    done = insert_locked(item, priority, key);
  }
  if (done) changed_.notify_all();
  return done;
}

bool Table::try_sample(std::size_t count, std::vector<SampledItem>& out) {
  {
    std::lock_guard lock(mutex_);
    if (!can_sample_locked(count)) return false;
    sample_locked(count, out);
  }
  changed_.notify_all();
  return true;
}

bool Table::insert(Transition item, double priority, std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  if (!changed_.wait_for(lock, timeout, [&] { return limiter_.can_insert(); })) return false;
  insert_locked(item, priority, nullptr);
  lock.unlock();
  changed_.notify_all();
  return true;
}

bool Table::sample(std::size_t count, std::vector<SampledItem>& out, std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  if (!changed_.wait_for(lock, timeout, [&] { return can_sample_locked(count); })) return false;
  sample_locked(count, out);
  lock.unlock();
  changed_.notify_all();
  return true;
}

void Table::update_priorities(const std::vector<Key>& keys, const std::vector<double>& priorities) {
  if (keys.size() != priorities.size()) throw std::invalid_argument("update_priorities: sizes differ");
  // All checked first: a refused message changes nothing.
  for (double p : priorities) {
    if (!valid_priority(p)) throw std::invalid_argument("priority must be in [0, 3.4e38]");
  }
  std::lock_guard lock(mutex_);
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const double p = priorities[i];
    Stored* stored = find_locked(keys[i]);
    if (stored == nullptr) continue;
    stored->priority = p;
    max_priority_ = std::max(max_priority_, p);
    sampler_->update(keys[i], p);
  }
}

std::size_t Table::size() const {
  std::lock_guard lock(mutex_);
  return size_locked();
}
std::int64_t Table::inserts() const {
  std::lock_guard lock(mutex_);
  return limiter_.inserts();
}
std::int64_t Table::samples() const {
  std::lock_guard lock(mutex_);
  return limiter_.samples();
}

}  // namespace ddsrl::replay
