// Table::save / Table::load: a table's snapshot, apart from table.cpp because it is as long
// as the table itself. Layout (io::Writer encoding):
//   options   string name, u64 capacity, string sampler, f64 priority_exponent,
//             i32 max_times_sampled, i64 min_size_to_sample, f64 samples_per_insert,
//             f64 error_buffer, u64 seed
//   counters  i64 inserts, i64 samples, u64 next_key, i64 samples_left, f64 max_priority,
//             the generator (io::write_rng)
//   items     u64s keys (ascending), doubles priorities, i32s times_sampled; bool same sizes:
//             then u64 obs, action and next_obs sizes, else u32s of each per item; floats
//             obs, action, reward, next_obs, discount (item after item, columns of a batch)
//   sampler   its save_state()
// The FIFO remover is not written: keys rise with every insert, so its order is key order.
// Both item layouts (the ring and the hash map, table.hpp) write the same bytes.
#include <algorithm>
#include <cmath>
#include <ostream>
#include <span>

#include "core/io/rng_state.hpp"
#include "core/io/snapshot_file.hpp"
#include "replay/table.hpp"

namespace ddsrl::replay {
namespace {
constexpr std::size_t kMaxName = 256;
constexpr std::size_t kMaxWidth = 1 << 20;  // floats in one obs or action

template <class T>
std::span<const T> one(const T& v) {
  return {&v, 1};
}
}  // namespace

void Table::save(core::io::Writer& out) const {
  std::lock_guard lock(mutex_);
  const TableOptions& o = options_;
  out.string(o.name);
  out.u64(o.capacity);
  out.string(o.sampler);
  out.f64(o.priority_exponent);
  out.i32(o.max_times_sampled);
  out.i64(o.rate_limiter.min_size_to_sample);
  out.f64(o.rate_limiter.samples_per_insert);
  out.f64(o.rate_limiter.error_buffer);
  out.u64(o.seed);

  out.i64(limiter_.inserts());
  out.i64(limiter_.samples());
  out.u64(next_key_);
  out.i64(samples_left_);
  out.f64(max_priority_);
  core::io::write_rng(out, rng_);

  std::vector<Key> keys;
  std::vector<const Stored*> stored;
  keys.reserve(size_locked());
  stored.reserve(size_locked());
  if (ring_mode_) {  // already in key order, from the oldest
    const Key oldest = next_key_ - ring_.size();
    for (std::size_t i = 0; i < ring_.size(); ++i) {
      keys.push_back(oldest + i);
      stored.push_back(&ring_[(ring_head_ + i) % ring_.size()]);
    }
  } else {
    for (const auto& entry : items_) keys.push_back(entry.first);
    std::sort(keys.begin(), keys.end());
    for (Key k : keys) stored.push_back(&items_.at(k));
  }
  out.u64s(keys);
  out.u64(keys.size());
  for (const Stored* s : stored) out.values(one(s->priority));
  out.u64(keys.size());
  for (const Stored* s : stored) out.values(one(static_cast<std::int32_t>(s->times_sampled)));

  const bool same = std::all_of(stored.begin(), stored.end(), [&](const Stored* s) {
    return s->item.obs.size() == stored.front()->item.obs.size() &&
           s->item.action.size() == stored.front()->item.action.size() &&
           s->item.next_obs.size() == stored.front()->item.next_obs.size();
  });
  out.boolean(same);
  std::size_t obs = 0, action = 0, next = 0;
  if (same) {
    const Transition* first = stored.empty() ? nullptr : &stored.front()->item;
    out.u64(first ? first->obs.size() : 0);
    out.u64(first ? first->action.size() : 0);
    out.u64(first ? first->next_obs.size() : 0);
  } else {
    for (auto field : {&Transition::obs, &Transition::action, &Transition::next_obs}) {
      out.u64(stored.size());
      for (const Stored* s : stored) out.values(one(static_cast<std::uint32_t>((s->item.*field).size())));
    }
  }
  for (const Stored* s : stored) {
    obs += s->item.obs.size();
    action += s->item.action.size();
    next += s->item.next_obs.size();
  }
  out.reserve(out.size() + 4 * (obs + action + next + 2 * stored.size()) + 64);
  out.u64(obs);
  for (const Stored* s : stored) out.values<float>(s->item.obs);
  out.u64(action);
  for (const Stored* s : stored) out.values<float>(s->item.action);
  out.u64(stored.size());
  for (const Stored* s : stored) out.values(one(s->item.reward));
  out.u64(next);
  for (const Stored* s : stored) out.values<float>(s->item.next_obs);
  out.u64(stored.size());
  for (const Stored* s : stored) out.values(one(s->item.discount));

  sampler_->save_state(out);
}

void Table::save(std::ostream& out) const {
  core::io::SnapshotBuilder file("replay");
  save(file.section("table." + options_.name));
  const std::vector<std::uint8_t> bytes = file.finish();
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

std::unique_ptr<Table> Table::load(core::io::Reader& in) {
  TableOptions o;
  o.name = in.string("table name", kMaxName);
  o.capacity = in.u64("table capacity");
  o.sampler = in.string("table sampler", 32);
  o.priority_exponent = in.finite_f64("table priority exponent");
  o.max_times_sampled = in.i32("table max_times_sampled");
  o.rate_limiter.min_size_to_sample = in.i64("rate limiter min_size_to_sample");
  o.rate_limiter.samples_per_insert = in.finite_f64("rate limiter samples_per_insert");
  o.rate_limiter.error_buffer = in.finite_f64("rate limiter error_buffer");
  o.seed = in.u64("table seed");

  const std::int64_t inserts = in.i64("table inserts"), samples = in.i64("table samples");
  const Key next_key = in.u64("table next key");
  const std::int64_t samples_left = in.i64("table samples left");
  const double max_priority = in.finite_f64("table max priority");
  std::mt19937_64 rng = core::io::read_rng(in, "table generator");
  if (inserts < 0 || samples < 0) in.fail("table inserts", "negative counters");

  // Counts first, each bounded by the bytes left, then the table (which reserves for them).
  const std::vector<Key> keys = in.u64s("table keys", o.capacity);
  const std::size_t n = keys.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (keys[i] == 0 || keys[i] >= next_key || (i > 0 && keys[i] <= keys[i - 1])) {
      in.fail("table keys", "keys must rise, each in [1, next key " + std::to_string(next_key) + ")");
    }
  }
  if (static_cast<std::uint64_t>(inserts) < n) in.fail("table inserts", "fewer inserts than items");
  // The ring layout (table.hpp) for what every table saved without max_times_sampled is: keys
  // consecutive up to the next key, and either never evicted (keys from 1) or full. (Either
  // bounds the sampler's flat key index by the items in the file, whatever the keys.) Anything
  // else that passes the checks here, which loaded before, loads into the hash layout as before.
  const bool consecutive = n == 0 ? next_key == 1 : keys.front() + (n - 1) == keys.back() && keys.back() + 1 == next_key;
  const bool ring = consecutive && (next_key == n + 1 || n == o.capacity);
  std::unique_ptr<Table> table;
  try {
    table.reset(new Table(o, n, ring));
  } catch (const std::invalid_argument& e) {
    in.fail("table options", e.what());
  }
  const std::vector<double> priorities = in.doubles("table priorities", n);
  const std::vector<std::int32_t> times = in.i32s("table times sampled", n);
  if (priorities.size() != n || times.size() != n) in.fail("table items", "one priority and count per key expected");
  std::int64_t left = 0;
  double highest = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!valid_priority(priorities[i])) in.fail("table priorities", "outside [0, 3.4e38] or not a number");
    const int t = times[i];
    if (t < 0 || (o.max_times_sampled > 0 && t >= o.max_times_sampled)) {
      in.fail("table times sampled", std::to_string(t) + " with max_times_sampled " + std::to_string(o.max_times_sampled));
    }
    if (o.max_times_sampled > 0) left += o.max_times_sampled - t;
    highest = std::max(highest, priorities[i]);
  }
  if (samples_left != left) in.fail("table samples left", std::to_string(samples_left) + " where the items give " + std::to_string(left));
  if (max_priority < highest || max_priority < 1.0 || !valid_priority(max_priority)) {
    in.fail("table max priority", "below an item's priority (or 1), or above 3.4e38");
  }

  std::vector<std::uint32_t> lengths[3];
  if (in.boolean("table items of one size")) {
    for (auto& l : lengths) {
      const std::uint64_t size = in.u64("table item size");
      if (size > kMaxWidth) in.fail("table item size", std::to_string(size) + " floats");
      l.assign(n, static_cast<std::uint32_t>(size));
    }
  } else {
    for (auto& l : lengths) {
      l = in.u32s("table item sizes", n);
      if (l.size() != n) in.fail("table item sizes", "one size per item expected");
      for (std::uint32_t x : l) {
        if (x > kMaxWidth) in.fail("table item sizes", std::to_string(x) + " floats");
      }
    }
  }
  // Each column: its count must be what the sizes add up to, and the bytes must be there
  // before the items' vectors are allocated.
  const auto column = [&in, n](const char* field, const std::vector<std::uint32_t>* sizes) {
    std::uint64_t total = n;
    if (sizes != nullptr) {
      total = 0;
      for (std::uint32_t x : *sizes) total += x;
    }
    if (in.count(field, 4, total) != total) in.fail(field, "its count is not what the item sizes add up to");
  };
  std::vector<Stored> stored(n);
  column("table obs", &lengths[0]);
  for (std::size_t i = 0; i < n; ++i) {
    stored[i].item.obs.resize(lengths[0][i]);
    in.values<float>("table obs", stored[i].item.obs);
  }
  column("table actions", &lengths[1]);
  for (std::size_t i = 0; i < n; ++i) {
    stored[i].item.action.resize(lengths[1][i]);
    in.values<float>("table actions", stored[i].item.action);
  }
  column("table rewards", nullptr);
  for (std::size_t i = 0; i < n; ++i) in.values<float>("table rewards", std::span<float>(&stored[i].item.reward, 1));
  column("table next obs", &lengths[2]);
  for (std::size_t i = 0; i < n; ++i) {
    stored[i].item.next_obs.resize(lengths[2][i]);
    in.values<float>("table next obs", stored[i].item.next_obs);
  }
  column("table discounts", nullptr);
  for (std::size_t i = 0; i < n; ++i) in.values<float>("table discounts", std::span<float>(&stored[i].item.discount, 1));

  table->sampler_->load_state(in);
  if (table->sampler_->size() != n) {
    in.fail("table sampler", std::to_string(table->sampler_->size()) + " keys for " + std::to_string(n) + " items");
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!table->sampler_->contains(keys[i])) in.fail("table sampler", "item " + std::to_string(keys[i]) + " is not in it");
    stored[i].priority = priorities[i];
    stored[i].times_sampled = times[i];
    if (table->ring_mode_) {
      table->ring_.push_back(std::move(stored[i]));
    } else {
      table->remover_.insert(keys[i]);
      table->items_.emplace(keys[i], std::move(stored[i]));
    }
  }
  table->next_key_ = next_key;
  table->samples_left_ = samples_left;
  table->max_priority_ = max_priority;
  table->rng_ = rng;
  table->limiter_.restore(inserts, samples);
  return table;
}

}  // namespace ddsrl::replay
