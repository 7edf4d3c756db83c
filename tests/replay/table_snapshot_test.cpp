// Replay state, exactly: a property test over random operation sequences (inserts that evict,
// samples that exhaust max_times_sampled, priority updates, zero priorities) on every sampler
// and rate limiter setting: save at a random point, load, and the original and the restored
// table give identical results for every later operation and end in identical states. The
// same for the n-step streams of ExperienceIngest. And every hostile table snapshot (every
// truncation, inconsistent sampler state, huge counts) is refused with io::FormatError.
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "core/experience.hpp"
#include "core/io/rng_state.hpp"
#include "core/io/snapshot_file.hpp"
#include "replay/experience_ingest.hpp"
#include "replay/key_index.hpp"
#include "replay/table.hpp"

using namespace ddsrl;
using namespace ddsrl::replay;
using core::Key;

namespace {

std::vector<std::uint8_t> bytes_of(const Table& t) {
  core::io::Writer w;
  t.save(w);
  return {w.bytes().begin(), w.bytes().end()};
}

std::unique_ptr<Table> restored(const std::vector<std::uint8_t>& bytes) {
  core::io::Reader r(bytes, "memory", "table");
  auto t = Table::load(r);
  r.expect_end("the table");
  return t;
}

TableOptions random_options(std::mt19937_64& rng) {
  TableOptions o;
  const char* samplers[] = {"uniform", "prioritized", "fifo"};
  o.sampler = samplers[rng() % 3];
  o.capacity = 3 + rng() % 40;
  o.priority_exponent = (rng() % 5) / 4.0;
  o.max_times_sampled = rng() % 3 == 0 ? static_cast<int>(1 + rng() % 3) : 0;
  o.rate_limiter.min_size_to_sample = static_cast<std::int64_t>(1 + rng() % std::min<std::size_t>(o.capacity, 4));
  if (rng() % 3 == 0) {
    o.rate_limiter.samples_per_insert = 0;  // no ratio
  } else {
    o.rate_limiter.samples_per_insert = 0.25 * static_cast<double>(1 + rng() % 8);
    if (o.max_times_sampled > 0) o.rate_limiter.samples_per_insert = std::min<double>(o.rate_limiter.samples_per_insert, o.max_times_sampled);
  }
  o.rate_limiter.error_buffer = (o.rate_limiter.samples_per_insert + 1) / 2 + static_cast<double>(rng() % 20);
  o.seed = rng();
  return o;
}

// One operation on a table, its results as text (so two tables can be compared op by op).
struct Operation {
  int kind;  // 0 insert, 1 sample, 2 update priorities
  Transition item;
  double priority;
  std::size_t count;
  std::vector<Key> keys;
  std::vector<double> priorities;
};

std::string apply(Table& t, const Operation& op) {
  std::string out;
  const auto bits = [](double v) {
    std::uint64_t b = 0;
    std::memcpy(&b, &v, sizeof b);
    return std::to_string(b);
  };
  if (op.kind == 0) {
    Key k = 0;
    const bool ok = t.try_insert(op.item, op.priority, &k);
    out = "insert " + std::to_string(ok) + " " + std::to_string(k);
  } else if (op.kind == 1) {
    std::vector<SampledItem> s;
    const bool ok = t.try_sample(op.count, s);
    out = "sample " + std::to_string(ok);
    for (const SampledItem& i : s) {
      out += " " + std::to_string(i.key) + "/" + bits(i.probability) + "/" + std::to_string(i.table_size) + "/" +
             bits(i.item.reward) + "/" + std::to_string(i.item.obs.size());
    }
  } else {
    t.update_priorities(op.keys, op.priorities);
    out = "update";
  }
  return out + " size " + std::to_string(t.size()) + " " + std::to_string(t.inserts()) + " " +
         std::to_string(t.samples());
}

std::vector<Operation> random_operations(std::mt19937_64& rng, int n, bool ragged, bool zeros) {
  std::vector<Operation> ops;
  std::normal_distribution<float> normal;
  Key highest = 0;
  for (int i = 0; i < n; ++i) {
    Operation op{};
    const unsigned r = static_cast<unsigned>(rng() % 10);
    op.kind = r < 5 ? 0 : r < 8 ? 1 : 2;
    if (op.kind == 0) {
      const std::size_t d = ragged ? 1 + rng() % 4 : 3;
      for (std::size_t j = 0; j < d; ++j) op.item.obs.push_back(normal(rng));
      op.item.action = {static_cast<float>(rng() % 2)};
      op.item.reward = normal(rng);
      op.item.next_obs = op.item.obs;
      op.item.discount = rng() % 5 == 0 ? 0.0f : 0.99f;
      op.priority = rng() % 3 == 0 ? -1.0 : (zeros ? 0.0 : 0.1 + (rng() % 100) / 10.0);
      ++highest;
    } else if (op.kind == 1) {
      op.count = 1 + rng() % 6;
    } else {
      // Live and evicted keys alike (evicted ones are ignored).
      for (int j = 0; j < 4 && highest > 0; ++j) {
        op.keys.push_back(1 + rng() % highest);
        op.priorities.push_back(zeros ? 0.0 : (rng() % 50) / 5.0);
      }
    }
    ops.push_back(std::move(op));
  }
  return ops;
}

}  // namespace

TEST(TableSnapshot, RestoredTablesBehaveIdenticallyAfterEvictionsAndUpdates) {
  int saved_with_evictions = 0;
  for (std::uint64_t seed = 1; seed <= 300; ++seed) {
    std::mt19937_64 rng(seed);
    const TableOptions o = random_options(rng);
    const bool ragged = seed % 5 == 0, zeros = seed % 11 == 0;
    const std::vector<Operation> ops = random_operations(rng, 300, ragged, zeros);
    const std::size_t at = rng() % ops.size();
    Table a(o);
    for (std::size_t i = 0; i < at; ++i) apply(a, ops[i]);
    const std::vector<std::uint8_t> saved = bytes_of(a);
    auto b = restored(saved);
    ASSERT_EQ(bytes_of(*b), saved) << "seed " << seed << ": a restored table saves the same bytes";
    EXPECT_TRUE(b->options() == o);
    if (a.inserts() > static_cast<std::int64_t>(o.capacity)) ++saved_with_evictions;
    for (std::size_t i = at; i < ops.size(); ++i) {
      ASSERT_EQ(apply(a, ops[i]), apply(*b, ops[i])) << "seed " << seed << " (" << o.sampler << "), operation " << i
                                                     << " after a snapshot at " << at;
    }
    ASSERT_EQ(bytes_of(a), bytes_of(*b)) << "seed " << seed << ": the same state at the end";
  }
  EXPECT_GT(saved_with_evictions, 100) << "most snapshots were taken after evictions";
}

// The uniform sampler's swap-erase order matters: a table rebuilt from its items alone (keys
// in order) samples differently after evictions. This is what the old checkpoints lost.
TEST(TableSnapshot, TheUniformKeyOrderIsPartOfTheState) {
  TableOptions o;
  o.capacity = 10;
  o.rate_limiter = {1, 0.0, 1.0};
  o.seed = 4;
  Table a(o);
  for (int i = 0; i < 25; ++i) a.try_insert(Transition{{static_cast<float>(i)}, {0}, 0, {0}, 1}, 1.0);
  const std::vector<std::uint8_t> saved = bytes_of(a);
  auto b = restored(saved);
  // The same table with its items inserted afresh (keys in order) at the same generator state.
  Table c(o);
  std::vector<SampledItem> all;
  for (int i = 15; i < 25; ++i) c.try_insert(Transition{{static_cast<float>(i)}, {0}, 0, {0}, 1}, 1.0);
  std::vector<SampledItem> sa, sb, sc;
  a.try_sample(50, sa);
  b->try_sample(50, sb);
  c.try_sample(50, sc);
  std::vector<float> va, vb, vc;
  for (auto& s : sa) va.push_back(s.item.obs[0]);
  for (auto& s : sb) vb.push_back(s.item.obs[0]);
  for (auto& s : sc) vc.push_back(s.item.obs[0]);
  EXPECT_EQ(va, vb);
  EXPECT_NE(va, vc) << "the key order after swap-erase evictions differs from insertion order";
}

TEST(TableSnapshot, HostileSnapshotsAreRefused) {
  TableOptions o;
  o.sampler = "prioritized";
  o.capacity = 8;
  o.max_times_sampled = 2;
  o.rate_limiter = {2, 1.0, 10.0};
  Table a(o);
  for (int i = 0; i < 12; ++i) a.try_insert(Transition{{1, 2}, {0}, 1, {2, 3}, 0.9f}, 0.5 + i);
  std::vector<SampledItem> s;
  a.try_sample(3, s);
  const std::vector<std::uint8_t> saved = bytes_of(a);
  for (std::size_t n = 0; n < saved.size(); ++n) {
    core::io::Reader r(std::span<const std::uint8_t>(saved).first(n), "t", "table.replay");
    EXPECT_THROW(Table::load(r), core::io::FormatError) << "cut at " << n;
  }
  // Single flipped bits of the payload either load (a different but consistent table) or fail
  // with io::FormatError: never a crash, never another exception.
  for (std::size_t i = 0; i < saved.size(); ++i) {
    std::vector<std::uint8_t> flipped = saved;
    flipped[i] ^= 0x40;
    core::io::Reader r(flipped, "t", "table.replay");
    try {
      auto t = Table::load(r);
      std::vector<SampledItem> out;
      t->try_sample(2, out);
    } catch (const core::io::FormatError&) {
    }
  }
  // In a snapshot file, the checksum names the table's section.
  core::io::SnapshotBuilder file("replay");
  a.save(file.section("table.replay"));
  std::vector<std::uint8_t> whole = file.finish();
  whole[whole.size() / 2] ^= 1;
  try {
    core::io::SnapshotFile::parse(whole, "replay-1.snap", "replay");
    FAIL();
  } catch (const core::io::FormatError& e) {
    EXPECT_EQ(e.section(), "table.replay");
    EXPECT_NE(e.reason().find("checksum mismatch"), std::string::npos);
  }
  // A crafted table claiming 2^40 items in a few bytes.
  core::io::Writer w;
  w.string("replay");
  w.u64(std::uint64_t(1) << 41);
  w.string("uniform");
  for (int i = 0; i < 8; ++i) w.u64(0);
  core::io::Reader r(w.bytes(), "t", "table");
  EXPECT_THROW(Table::load(r), core::io::FormatError);
}

// The ring layout (a table without max_times_sampled) against the hash layout it replaced,
// op by op over random sequences on every sampler: the same keys, samples, probabilities,
// evicted items handed back, sizes and counters, and the same snapshot bytes, also across a
// snapshot taken from one layout and loaded into the other.
TEST(TableRing, BehavesExactlyAsTheHashLayout) {
  int evicting = 0;
  for (std::uint64_t seed = 1; seed <= 300; ++seed) {
    std::mt19937_64 rng(seed);
    TableOptions o = random_options(rng);
    o.max_times_sampled = 0;
    if (rng() % 4 == 0) o.capacity = 1 + rng() % 3;  // tiny rings wrap often
    o.rate_limiter.min_size_to_sample = std::min<std::int64_t>(o.rate_limiter.min_size_to_sample, static_cast<std::int64_t>(o.capacity));
    const bool ragged = seed % 5 == 0, zeros = seed % 11 == 0;
    const std::vector<Operation> ops = random_operations(rng, 400, ragged, zeros);
    Table ring(o);
    std::unique_ptr<Table> hashed = Table::hashed_for_testing(o);
    const std::size_t at = rng() % ops.size();
    std::unique_ptr<Table> reloaded;  // from the hash layout's snapshot at `at`: a ring
    for (std::size_t i = 0; i < ops.size(); ++i) {
      if (i == at) {
        ASSERT_EQ(bytes_of(ring), bytes_of(*hashed)) << "seed " << seed << " at " << i;
        reloaded = restored(bytes_of(*hashed));
      }
      const Operation& op = ops[i];
      if (op.kind == 0) {  // try_move_in: what comes back must be the same too
        Transition a = op.item, b = op.item;
        Key ka = 0, kb = 0;
        ASSERT_EQ(ring.try_move_in(a, op.priority, &ka), hashed->try_move_in(b, op.priority, &kb)) << "seed " << seed;
        ASSERT_EQ(ka, kb) << "seed " << seed << ", operation " << i;
        ASSERT_EQ(a, b) << "seed " << seed << ", operation " << i << ": the evicted item handed back";
        if (reloaded) {
          Transition c = op.item;
          reloaded->try_move_in(c, op.priority);
          ASSERT_EQ(c, b) << "seed " << seed << ", operation " << i;
        }
        continue;
      }
      const std::string expected = apply(*hashed, op);
      ASSERT_EQ(apply(ring, op), expected) << "seed " << seed << " (" << o.sampler << "), operation " << i;
      if (reloaded) {
        ASSERT_EQ(apply(*reloaded, op), expected) << "seed " << seed << ", operation " << i << " (reloaded)";
      }
    }
    ASSERT_EQ(bytes_of(ring), bytes_of(*hashed)) << "seed " << seed << ": the same state at the end";
    ASSERT_EQ(bytes_of(*reloaded), bytes_of(*hashed)) << "seed " << seed;
    if (hashed->inserts() > static_cast<std::int64_t>(o.capacity)) ++evicting;
  }
  EXPECT_GT(evicting, 200) << "most sequences evicted";
}

// What the ring layout cannot hold (keys with gaps without max_times_sampled: no writer made
// them, but such a file loaded before) still loads, into the hash layout, and behaves and
// saves as before.
TEST(TableRing, ASnapshotWithGapsInItsKeysLoadsIntoTheHashLayout) {
  TableOptions o;
  o.capacity = 4;
  o.rate_limiter = {1, 0.0, 1.0};
  o.seed = 3;
  core::io::Writer w;
  w.string(o.name);
  w.u64(o.capacity);
  w.string(o.sampler);
  w.f64(o.priority_exponent);
  w.i32(o.max_times_sampled);
  w.i64(o.rate_limiter.min_size_to_sample);
  w.f64(o.rate_limiter.samples_per_insert);
  w.f64(o.rate_limiter.error_buffer);
  w.u64(o.seed);
  w.i64(9);  // inserts
  w.i64(0);  // samples
  w.u64(10);  // next key
  w.i64(0);  // samples left
  w.f64(1.0);
  std::mt19937_64 rng(o.seed);
  core::io::write_rng(w, rng);
  const std::vector<Key> keys = {2, 5, 9};
  w.u64s(keys);
  w.doubles(std::vector<double>{1.0, 1.0, 1.0});
  w.i32s(std::vector<std::int32_t>{0, 0, 0});
  w.boolean(true);
  w.u64(1);
  w.u64(1);
  w.u64(1);
  w.floats(std::vector<float>{2, 5, 9});  // obs
  w.floats(std::vector<float>{0, 0, 0});  // action
  w.floats(std::vector<float>{0, 0, 0});  // reward
  w.floats(std::vector<float>{3, 6, 10});  // next obs
  w.floats(std::vector<float>{1, 1, 1});  // discount
  w.u64s(std::vector<Key>{9, 2, 5});  // the uniform sampler's order
  const std::vector<std::uint8_t> saved(w.bytes().begin(), w.bytes().end());
  auto t = restored(saved);
  EXPECT_EQ(bytes_of(*t), saved);
  EXPECT_EQ(t->size(), 3u);
  std::vector<SampledItem> out;
  ASSERT_TRUE(t->try_sample(60, out));
  for (const SampledItem& s : out) {
    EXPECT_TRUE(s.key == 2 || s.key == 5 || s.key == 9) << s.key;
    EXPECT_EQ(s.item.obs[0], static_cast<float>(s.key));
  }
  // The next insert fills the table, the one after evicts the oldest (2).
  Transition a{{10}, {0}, 0, {11}, 1}, b{{11}, {0}, 0, {12}, 1};
  Key ka = 0, kb = 0;
  ASSERT_TRUE(t->try_move_in(a, 1.0, &ka));
  ASSERT_TRUE(t->try_move_in(b, 1.0, &kb));
  EXPECT_EQ(ka, 10u);
  EXPECT_EQ(kb, 11u);
  EXPECT_EQ(b.obs, std::vector<float>{2}) << "key 2, the oldest, handed back";
  EXPECT_EQ(t->size(), 4u);
}

TEST(KeyIndex, AWindowFindsKeysWithoutHashingAndRefusesKeysBeyondIt) {
  KeyIndex flat(4), hashed;
  for (Key k = 7; k < 11; ++k) {
    ASSERT_TRUE(flat.set(k, k * 10));
    ASSERT_TRUE(hashed.set(k, k * 10));
  }
  EXPECT_EQ(flat.size(), 4u);
  EXPECT_FALSE(flat.set(11, 1)) << "11 shares 7's slot while 7 is held";
  EXPECT_EQ(flat.find(7), 70u);
  flat.erase(7);
  hashed.erase(7);
  EXPECT_TRUE(flat.set(11, 110));
  hashed.set(11, 110);
  for (Key k = 0; k < 20; ++k) EXPECT_EQ(flat.find(k), hashed.find(k)) << k;
  flat.erase(3);  // 3 is not held (7 was in its slot, now 11): nothing changes
  EXPECT_EQ(flat.find(11), 110u);
  EXPECT_EQ(flat.size(), 4u);
  EXPECT_EQ(flat.find(3), KeyIndex::npos);
  EXPECT_TRUE(KeyIndex(std::size_t(1) << 40).fits(3, 3));
  EXPECT_FALSE(KeyIndex(std::size_t(1) << 40).fits(std::size_t(1) << 39, 3));
}

// A ring table's snapshot whose sampler names a key far beyond its few items (a huge capacity
// in the file) is refused as malformed; the flat key index is never sized by the key.
TEST(TableRing, ASamplerKeyFarBeyondTheItemsIsRefused) {
  for (const char* sampler : {"uniform", "prioritized"}) {
    TableOptions o;
    o.sampler = sampler;
    o.capacity = std::size_t(1) << 40;
    o.rate_limiter = {1, 0.0, 1.0};
    auto t = Table::hashed_for_testing(o);  // saves what a ring would; reserves little
    for (int i = 0; i < 3; ++i) t->try_insert(Transition{{1}, {0}, 0, {2}, 1}, 1.0);
    std::vector<std::uint8_t> bytes = bytes_of(*t);
    // The uniform sampler's keys and the prioritized sampler's free slots end the snapshot;
    // for the prioritized one put the far key into the slot keys (before 13 free slots).
    const std::size_t at = std::string(sampler) == "uniform" ? bytes.size() - 8 : bytes.size() - 8 * (13 + 1) - 8 * 14;
    const std::uint64_t far = std::uint64_t(1) << 39;
    std::memcpy(&bytes[at], &far, 8);
    core::io::Reader r(bytes, "t", "table");
    EXPECT_THROW(Table::load(r), core::io::FormatError) << sampler;
  }
}

namespace {

// Random off-policy chunks of `actors` actors with 2 envs each, with episode ends, restarts
// (new incarnations) and gaps.
std::vector<core::ExperienceChunk> random_chunks(std::mt19937_64& rng, int count) {
  std::vector<core::ExperienceChunk> chunks;
  std::normal_distribution<float> normal;
  std::uint32_t incarnation[3] = {1, 1, 1};
  std::uint64_t number[3] = {0, 0, 0};
  for (int c = 0; c < count; ++c) {
    core::ExperienceChunk k;
    const std::uint32_t actor = static_cast<std::uint32_t>(rng() % 3);
    if (rng() % 20 == 0) {
      ++incarnation[actor];
      number[actor] = 0;
    }
    if (rng() % 25 == 0) ++number[actor];  // a gap
    k.header = {actor, incarnation[actor], number[actor]++, 0};
    k.obs_dim = 2;
    k.action_dim = 1;
    k.envs = 2;
    for (int s = 0; s < 6; ++s) {
      k.env_index.push_back(static_cast<std::uint32_t>(s % 2));
      for (int d = 0; d < 2; ++d) {
        k.obs.push_back(normal(rng));
        k.next_obs.push_back(normal(rng));
      }
      k.action.push_back(static_cast<float>(rng() % 2));
      k.reward.push_back(normal(rng));
      k.terminated.push_back(rng() % 9 == 0);
      k.truncated.push_back(rng() % 17 == 0);
    }
    chunks.push_back(std::move(k));
  }
  return chunks;
}

std::vector<std::uint8_t> bytes_of(const ExperienceIngest& in) {
  core::io::Writer w;
  in.save(w);
  return {w.bytes().begin(), w.bytes().end()};
}

}  // namespace

TEST(IngestSnapshot, RestoredStreamsCompleteTheSameTransitions) {
  for (std::uint64_t seed = 1; seed <= 100; ++seed) {
    std::mt19937_64 rng(seed);
    const int n = static_cast<int>(1 + rng() % 5);
    const std::vector<core::ExperienceChunk> chunks = random_chunks(rng, 40);
    const std::size_t at = rng() % chunks.size();
    ExperienceIngest a(n, 0.9f);
    std::vector<Transition> out_a, out_b;
    for (std::size_t i = 0; i < at; ++i) a.add(core::view(chunks[i]), out_a);
    const std::vector<std::uint8_t> saved = bytes_of(a);
    ExperienceIngest b(n, 0.9f);
    core::io::Reader r(saved);
    b.load(r);
    r.expect_end("the ingest");
    ASSERT_EQ(bytes_of(b), saved);
    out_a.clear();
    for (std::size_t i = at; i < chunks.size(); ++i) {
      a.add(core::view(chunks[i]), out_a);
      b.add(core::view(chunks[i]), out_b);
    }
    EXPECT_EQ(out_a, out_b) << "seed " << seed;
    EXPECT_EQ(a.stream_breaks(), b.stream_breaks());
    EXPECT_EQ(bytes_of(a), bytes_of(b));
  }
  // Another n or gamma is refused, and so is every truncation; the ingest is left unchanged.
  std::mt19937_64 rng(7);
  ExperienceIngest a(3, 0.99f);
  std::vector<Transition> out;
  for (const auto& c : random_chunks(rng, 10)) a.add(core::view(c), out);
  const std::vector<std::uint8_t> saved = bytes_of(a);
  ExperienceIngest other(2, 0.99f);
  core::io::Reader r(saved);
  EXPECT_THROW(other.load(r), core::io::FormatError);
  ExperienceIngest same(3, 0.99f);
  const std::vector<std::uint8_t> empty = bytes_of(same);
  for (std::size_t k = 0; k < saved.size(); ++k) {
    core::io::Reader cut(std::span<const std::uint8_t>(saved).first(k));
    EXPECT_THROW(same.load(cut), core::io::FormatError) << k;
    ASSERT_EQ(bytes_of(same), empty);
  }
}
