#include "replay/sampler.hpp"

#include <cmath>
#include <stdexcept>

namespace ddsrl::replay {

void UniformSampler::insert(Key key, double) {
  index_[key] = keys_.size();
  keys_.push_back(key);
}

void UniformSampler::erase(Key key) {
  const auto it = index_.find(key);
  if (it == index_.end()) return;
  const std::size_t i = it->second;
  keys_[i] = keys_.back();
  index_[keys_[i]] = i;
  keys_.pop_back();
  index_.erase(it);
}

Sample UniformSampler::sample(std::mt19937_64& rng) {
  std::uniform_int_distribution<std::size_t> pick(0, keys_.size() - 1);
  return {keys_[pick(rng)], 1.0 / static_cast<double>(keys_.size())};
}

PrioritizedSampler::PrioritizedSampler(double alpha) : alpha_(alpha) {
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
  for (std::size_t s = capacity_; s-- > old;) free_.push_back(s);
}

void PrioritizedSampler::set(std::size_t slot, double value) {
  std::size_t i = capacity_ + slot;
  tree_[i] = value;
  for (i /= 2; i >= 1; i /= 2) tree_[i] = tree_[2 * i] + tree_[2 * i + 1];
}

void PrioritizedSampler::insert(Key key, double priority) {
  if (!(priority >= 0.0) || !std::isfinite(priority)) throw std::invalid_argument("priority must be finite and >= 0");
  if (free_.empty()) grow();
  const std::size_t slot = free_.back();
  free_.pop_back();
  key_at_[slot] = key;
  slot_of_[key] = slot;
  max_priority_ = std::max(max_priority_, priority);
  set(slot, std::pow(priority, alpha_));
}

void PrioritizedSampler::erase(Key key) {
  const auto it = slot_of_.find(key);
  if (it == slot_of_.end()) return;
  set(it->second, 0.0);
  free_.push_back(it->second);
  slot_of_.erase(it);
}

void PrioritizedSampler::update(Key key, double priority) {
  if (!(priority >= 0.0) || !std::isfinite(priority)) throw std::invalid_argument("priority must be finite and >= 0");
  const auto it = slot_of_.find(key);
  if (it == slot_of_.end()) return;  // evicted meanwhile: nothing to do
  max_priority_ = std::max(max_priority_, priority);
  set(it->second, std::pow(priority, alpha_));
}

Sample PrioritizedSampler::sample(std::mt19937_64& rng) {
  const double total = tree_[1];
  if (!(total > 0.0)) {  // every priority zero: fall back to uniform over live items
    std::uniform_int_distribution<std::size_t> pick(0, slot_of_.size() - 1);
    auto it = slot_of_.begin();
    std::advance(it, static_cast<long>(pick(rng)));
    return {it->first, 1.0 / static_cast<double>(slot_of_.size())};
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

void FifoSampler::insert(Key key, double) { queue_.push(key); }

void FifoSampler::erase(Key key) { queue_.erase(key); }

Sample FifoSampler::sample(std::mt19937_64&) { return {queue_.oldest(), 1.0}; }

std::unique_ptr<Sampler> make_sampler(const std::string& name, double alpha) {
  if (name == "uniform") return std::make_unique<UniformSampler>();
  if (name == "prioritized") return std::make_unique<PrioritizedSampler>(alpha);
  if (name == "fifo") return std::make_unique<FifoSampler>();
  throw std::invalid_argument("unknown sampler '" + name + "' (valid: uniform, prioritized, fifo)");
}

}  // namespace ddsrl::replay
