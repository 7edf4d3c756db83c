// Replay tables: property tests of the samplers, n-step returns and the rate limiter, and the
// table's limits and checkpoints.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>
#include <sstream>
#include <thread>

#include "core/chunk_validator.hpp"
#include "replay/nstep.hpp"
#include "replay/rate_limiter.hpp"
#include "replay/sampler.hpp"
#include "replay/table.hpp"

using namespace ddsrl::replay;
using ddsrl::core::Key;
using ddsrl::core::ChunkExpectation;
using ddsrl::core::validate_chunk;

namespace {
Transition item(float v) { return Transition{{v}, {0.0f}, v, {v + 1}, 0.99f}; }

// A prioritized table sampling in proportion to the priorities themselves (exponent 1), no
// rate limit to speak of.
TableOptions proportional() {
  TableOptions o;
  o.sampler = "prioritized";
  o.priority_exponent = 1.0;
  o.rate_limiter = {1, 0.0, 1.0};
  return o;
}

// Pearson's chi-square statistic of observed counts against expected probabilities.
double chi_square(const std::vector<long>& counts, const std::vector<double>& p, long n) {
  double stat = 0;
  for (std::size_t i = 0; i < counts.size(); ++i) {
    const double e = p[i] * n;
    stat += (counts[i] - e) * (counts[i] - e) / e;
  }
  return stat;
}
}  // namespace

TEST(PrioritizedSampler, FrequenciesMatchPrioritiesChiSquare) {
  for (double alpha : {1.0, 0.6}) {
    PrioritizedSampler sampler(alpha);
    std::mt19937_64 rng(1);
    std::uniform_real_distribution<double> u(0.1, 5.0);
    const int n = 20;
    std::vector<double> priority(n), p(n);
    double total = 0;
    for (int i = 0; i < n; ++i) {
      priority[i] = u(rng);
      sampler.insert(100 + i, priority[i]);
      total += std::pow(priority[i], alpha);
    }
    // Churn the tree: erase and update some, so slots are reused and sums recomputed.
    sampler.erase(105);
    sampler.insert(105, priority[5]);
    sampler.update(107, 3.0);
    priority[7] = 3.0;
    total = 0;
    for (int i = 0; i < n; ++i) total += std::pow(priority[i], alpha);
    for (int i = 0; i < n; ++i) p[i] = std::pow(priority[i], alpha) / total;
    std::vector<long> counts(n, 0);
    const long draws = 200000;
    for (long k = 0; k < draws; ++k) {
      const Sample s = sampler.sample(rng);
      ++counts[s.key - 100];
      ASSERT_NEAR(s.probability, p[s.key - 100], 1e-12);
    }
    // chi-square with 19 degrees of freedom: the 0.999 quantile is 43.82.
    EXPECT_LT(chi_square(counts, p, draws), 43.82) << "alpha " << alpha;
  }
}

TEST(UniformSampler, FrequenciesAreUniformAfterErasures) {
  UniformSampler sampler;
  for (Key k = 0; k < 30; ++k) sampler.insert(k, 1.0);
  for (Key k = 0; k < 30; k += 3) sampler.erase(k);
  std::mt19937_64 rng(2);
  std::map<Key, long> counts;
  const long draws = 100000;
  for (long i = 0; i < draws; ++i) ++counts[sampler.sample(rng).key];
  ASSERT_EQ(counts.size(), 20u);
  std::vector<long> c;
  for (const auto& [k, v] : counts) {
    EXPECT_NE(k % 3, 0u);
    c.push_back(v);
  }
  EXPECT_LT(chi_square(c, std::vector<double>(20, 1.0 / 20), draws), 43.82);
}

TEST(NStep, MatchesBruteForceOnRandomEpisodes) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int n : {1, 3, 5}) {
    const float gamma = 0.9f;
    // A random stream of episodes ending by termination or truncation.
    struct Step {
      float obs, reward;
      bool terminated, truncated;
    };
    std::vector<Step> steps;
    for (int i = 0; i < 400; ++i) {
      const int r = static_cast<int>(rng() % 20);
      steps.push_back({static_cast<float>(i), u(rng), r == 0, r == 1});
    }
    steps.back().truncated = true;  // close the last episode
    NStepBuilder builder(n, gamma);
    std::vector<Transition> out;
    for (const Step& s : steps) {
      const float o = s.obs, a = 0.0f, next = s.obs + 0.5f;  // next obs of step i: i + 0.5
      builder.push(std::span(&o, 1), std::span(&a, 1), s.reward, std::span(&next, 1), s.terminated, s.truncated, out);
    }
    ASSERT_EQ(out.size(), steps.size());
    std::map<float, Transition> by_obs;
    for (const Transition& t : out) by_obs[t.obs[0]] = t;
    for (std::size_t i = 0; i < steps.size(); ++i) {
      // m = steps until n or the episode's end, whichever first.
      double reward = 0, weight = 1;
      bool terminated = false;
      int m = 0;
      while (m < n) {
        const Step& s = steps[i + m];
        reward += weight * s.reward;
        weight *= gamma;
        ++m;
        if (s.terminated || s.truncated) {
          terminated = s.terminated;
          break;
        }
      }
      const Transition& t = by_obs.at(static_cast<float>(i));
      EXPECT_NEAR(t.reward, reward, 1e-5) << "n " << n << " step " << i;
      EXPECT_FLOAT_EQ(t.discount, terminated ? 0.0f : static_cast<float>(std::pow(gamma, m))) << i;
      EXPECT_FLOAT_EQ(t.next_obs[0], static_cast<float>(i + m - 1) + 0.5f) << i;
    }
  }
}

TEST(RateLimiter, HoldsItsRatioUnderRandomInterleavingsAndNeverDeadlocks) {
  std::mt19937_64 rng(4);
  for (double spi : {0.25, 1.0, 4.0, 32.0}) {
    const double buffer = std::max(1.0, spi);
    RateLimiterOptions o{100, spi, buffer};
    RateLimiter limiter(o);
    std::int64_t size = 0;
    bool warmed = false;
    for (int step = 0; step < 200000; ++step) {
      const bool insert_ok = limiter.can_insert(), sample_ok = limiter.can_sample(size);
      ASSERT_TRUE(insert_ok || sample_ok) << "deadlock at spi " << spi;
      const bool try_insert = (rng() % 2) == 0;
      if (try_insert && insert_ok) {
        limiter.inserted();
        size = std::min<std::int64_t>(size + 1, 1000);
      } else if (!try_insert && sample_ok) {
        limiter.sampled();
        warmed = true;
      }
      const double d = limiter.inserts() * spi - limiter.samples();
      ASSERT_LE(d, o.min_size_to_sample * spi + buffer + 1e-9);
      if (warmed) {
        ASSERT_GE(d, o.min_size_to_sample * spi - buffer - 1e-9);
      }
    }
    EXPECT_TRUE(warmed);
    // After the warm-up inserts, samples track spi per insert to within the buffer.
    EXPECT_LE(std::abs(limiter.samples() - spi * (limiter.inserts() - o.min_size_to_sample)), buffer + 1e-9);
    EXPECT_GT(limiter.inserts(), 1000);
  }
}

TEST(RateLimiter, RejectsConfigurationsThatCouldDeadlock) {
  EXPECT_THROW(RateLimiter({10, 4.0, 1.0}), std::invalid_argument);
  EXPECT_THROW(RateLimiter({0, 1.0, 1.0}), std::invalid_argument);
  EXPECT_NO_THROW(RateLimiter({10, 4.0, 2.5}));
  TableOptions queue;
  queue.sampler = "fifo";
  queue.max_times_sampled = 1;
  queue.rate_limiter = {1, 2.0, 2.0};  // two samples per insert, but each item only once
  EXPECT_THROW(Table{queue}, std::invalid_argument);
  TableOptions small;
  small.capacity = 10;
  small.rate_limiter.min_size_to_sample = 11;
  EXPECT_THROW(Table{small}, std::invalid_argument);
}

TEST(Table, EvictsTheOldestAtCapacity) {
  TableOptions o;
  o.capacity = 5;
  o.rate_limiter = {1, 0.0, 1.0};
  Table table(o);
  for (int i = 0; i < 12; ++i) ASSERT_TRUE(table.try_insert(item(static_cast<float>(i))));
  EXPECT_EQ(table.size(), 5u);
  std::vector<SampledItem> out;
  ASSERT_TRUE(table.try_sample(2000, out));
  ASSERT_EQ(out.size(), 2000u);
  for (const SampledItem& s : out) EXPECT_GE(s.item.obs[0], 7.0f);
}

TEST(Table, AnInsertIntoAFullTableHandsBackTheEvictedItem) {
  // The replay reuses the evicted item's arrays for the next transitions it builds: what comes
  // back must be exactly the oldest item, and what goes in exactly the new one.
  TableOptions o;
  o.capacity = 3;
  o.rate_limiter = {1, 0.0, 1.0};
  Table table(o);
  for (int i = 0; i < 3; ++i) {
    Transition t = item(static_cast<float>(i));
    ASSERT_TRUE(table.try_move_in(t));
    EXPECT_TRUE(t.obs.empty()) << "room left: nothing is handed back";
  }
  for (int i = 3; i < 8; ++i) {
    Transition t = item(static_cast<float>(i));
    ASSERT_TRUE(table.try_move_in(t));
    ASSERT_EQ(t, item(static_cast<float>(i - 3))) << "the oldest, evicted, comes back whole";
  }
  std::vector<SampledItem> out;
  ASSERT_TRUE(table.try_sample(300, out));
  for (const SampledItem& s : out) {
    EXPECT_GE(s.item.obs[0], 5.0f);
    EXPECT_EQ(s.item, item(s.item.obs[0]));
  }
}

TEST(Table, QueueReturnsEachItemOnceInOrder) {
  TableOptions o;
  o.sampler = "fifo";
  o.max_times_sampled = 1;
  o.rate_limiter = {1, 1.0, 100.0};
  Table table(o);
  for (int i = 0; i < 10; ++i) table.try_insert(item(static_cast<float>(i)));
  std::vector<SampledItem> out;
  EXPECT_FALSE(table.try_sample(11, out));  // the ratio allows 10: nothing is taken
  EXPECT_TRUE(out.empty());
  EXPECT_TRUE(table.try_sample(10, out));
  ASSERT_EQ(out.size(), 10u);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(out[i].item.obs[0], static_cast<float>(i));
  EXPECT_EQ(table.size(), 0u);
}

TEST(Table, PrioritiesChangeSamplingAndNewItemsGetTheMaximum) {
  Table table(proportional());
  Key a = 0, b = 0;
  table.try_insert(item(1), 1.0, &a);
  table.try_insert(item(2), 3.0, &b);
  Key c = 0;
  table.try_insert(item(3), -1.0, &c);  // the largest so far: 3
  std::vector<SampledItem> out;
  table.try_sample(1, out);
  const double expected = out[0].key == a ? 1.0 / 7 : 3.0 / 7;
  EXPECT_NEAR(out[0].probability, expected, 1e-12);
  table.update_priorities({a, b, c}, {0.0, 0.0, 2.0});
  out.clear();
  table.try_sample(50, out);
  for (const SampledItem& s : out) EXPECT_EQ(s.key, c);
  EXPECT_THROW(table.update_priorities({a}, {-1.0}), std::invalid_argument);
}

// Priorities beyond a float's range (what |TD error| + epsilon can be) are refused whole: two
// near a double's largest summed the sum tree to infinity and every later sample had
// probability 0, which the learner refuses (fuzz: corpus priorities/defect-sum-tree-overflow).
TEST(Table, PrioritiesBeyondAFloatAreRefusedAndChangeNothing) {
  Table table(proportional());
  Key a = 0, b = 0;
  table.try_insert(item(1), 1.0, &a);
  table.try_insert(item(2), 1.0, &b);
  EXPECT_THROW(table.update_priorities({a, b}, {1.7e308, 1.7e308}), std::invalid_argument);
  EXPECT_THROW(table.update_priorities({a, b}, {3.0, std::nan("")}), std::invalid_argument);
  EXPECT_THROW(table.try_insert(item(3), 1e300), std::invalid_argument);
  std::vector<SampledItem> out;
  ASSERT_TRUE(table.try_sample(20, out));
  for (const SampledItem& s : out) EXPECT_NEAR(s.probability, 0.5, 1e-12);  // a is not at 3
  // The bound itself is taken, and the tree's sum stays finite.
  table.update_priorities({a, b}, {ddsrl::replay::kMaxPriority, ddsrl::replay::kMaxPriority});
  table.try_insert(item(4));  // at the largest priority
  out.clear();
  ASSERT_TRUE(table.try_sample(20, out));
  for (const SampledItem& s : out) EXPECT_NEAR(s.probability, 1.0 / 3, 1e-12);
}

TEST(Table, BlockingCallsWaitForTheRateLimiterWithADeadline) {
  TableOptions o;
  o.rate_limiter = {2, 1.0, 2.0};
  Table table(o);
  std::vector<SampledItem> out;
  EXPECT_FALSE(table.sample(1, out, std::chrono::milliseconds(20)));  // nothing yet: times out
  EXPECT_TRUE(table.insert(item(1), 1.0, std::chrono::milliseconds(20)));
  EXPECT_TRUE(table.insert(item(2), 1.0, std::chrono::milliseconds(20)));
  EXPECT_TRUE(table.sample(1, out, std::chrono::milliseconds(1000)));
  EXPECT_EQ(out.size(), 1u);
  // Another thread's insert wakes a waiting sampler.
  std::thread producer([&] { table.insert(item(3), 1.0, std::chrono::milliseconds(1000)); });
  EXPECT_TRUE(table.sample(2, out, std::chrono::milliseconds(5000)));
  producer.join();
}

TEST(Table, CheckpointRestoresExactly) {
  for (const char* sampler : {"uniform", "prioritized", "fifo"}) {
    TableOptions o;
    o.sampler = sampler;
    o.capacity = 1000;
    o.rate_limiter = {10, 2.0, 50.0};
    o.seed = 9;
    Table table(o);
    for (int i = 0; i < 40; ++i) table.try_insert(item(static_cast<float>(i)), 0.5 + i % 7);
    std::vector<SampledItem> warm;
    table.try_sample(30, warm);
    ddsrl::core::io::Writer file;
    table.save(file);
    ddsrl::core::io::Reader in(file.bytes());
    auto restored = Table::load(in);
    EXPECT_TRUE(in.at_end());
    EXPECT_EQ(restored->size(), table.size());
    EXPECT_EQ(restored->inserts(), table.inserts());
    EXPECT_EQ(restored->samples(), table.samples());
    std::vector<SampledItem> a, b;
    table.try_sample(20, a);
    restored->try_sample(20, b);
    ASSERT_EQ(a.size(), b.size()) << sampler;
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i].key, b[i].key) << sampler;
      EXPECT_EQ(a[i].item, b[i].item) << sampler;
      EXPECT_DOUBLE_EQ(a[i].probability, b[i].probability) << sampler;
    }
    // A new insert gets the same key in both.
    Key ka = 0, kb = 0;
    table.try_insert(item(99), 1.0, &ka);
    restored->try_insert(item(99), 1.0, &kb);
    EXPECT_EQ(ka, kb);
  }
  const std::string junk = "garbage";
  ddsrl::core::io::Reader bad({reinterpret_cast<const std::uint8_t*>(junk.data()), junk.size()});
  EXPECT_THROW(Table::load(bad), ddsrl::core::io::FormatError);
}

// Off-policy continuous actions must lie inside the run's box; without a box any finite
// action passes (on-policy Gaussians are unclipped).
TEST(ChunkValidator, HoldsContinuousActionsToTheBox) {
  ddsrl::core::ExperienceChunk chunk;
  chunk.obs_dim = 1;
  chunk.action_dim = 2;
  chunk.envs = 2;
  chunk.env_index = {0, 1};
  chunk.obs = {0.1f, 0.2f};
  chunk.next_obs = {0.3f, 0.4f};
  chunk.action = {-2.0f, 10.0f, 1.5f, 0.0f};  // on the bounds and inside
  chunk.reward = {1.0f, 2.0f};
  chunk.terminated = {0, 1};
  chunk.truncated = {0, 0};
  ChunkExpectation e;
  e.run = "r";
  e.obs_dim = 1;
  e.action_dim = 2;
  e.action_low = {-2.0f, 0.0f};
  e.action_high = {2.0f, 10.0f};
  auto check = [&](const ddsrl::core::ExperienceChunk& c, const ChunkExpectation& x) {
    return validate_chunk(ddsrl::core::view(c, "r"), x);
  };
  EXPECT_EQ(check(chunk, e), "");
  for (const auto& [index, value] : {std::pair(0, -2.0001f), std::pair(1, 10.5f), std::pair(3, -1e-6f),
                                     std::pair(2, 1e30f)}) {
    ddsrl::core::ExperienceChunk bad = chunk;
    bad.action[static_cast<std::size_t>(index)] = value;
    EXPECT_EQ(check(bad, e), "bad_action") << index << " " << value;
  }
  ddsrl::core::ExperienceChunk nan = chunk;
  nan.action[1] = NAN;
  EXPECT_EQ(check(nan, e), "non_finite");
  ChunkExpectation no_box = e;
  no_box.action_low.clear();
  no_box.action_high.clear();
  ddsrl::core::ExperienceChunk outside = chunk;
  outside.action[0] = -50.0f;
  EXPECT_EQ(check(outside, no_box), "");
  ChunkExpectation short_box = e;
  short_box.action_low.pop_back();
  EXPECT_EQ(check(chunk, short_box), "wrong_sizes");
}
