// core/replay_shards: which shard an actor feeds, how a batch is split over the shards, and the
// merged batch's probabilities against a brute-force count of what real tables sampled.
#include "core/replay_shards.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <numeric>

#include "replay/table.hpp"

namespace ddsrl::core {
namespace {

std::uint32_t sum(const std::vector<std::uint32_t>& v) { return std::accumulate(v.begin(), v.end(), 0u); }

TEST(ReplayShards, ActorsHashToShardsRoundRobin) {
  EXPECT_EQ(shard_of(0, 1), 0u);
  EXPECT_EQ(shard_of(7, 1), 0u);
  EXPECT_EQ(shard_of(0, 2), 0u);
  EXPECT_EQ(shard_of(1, 2), 1u);
  EXPECT_EQ(shard_of(2, 2), 0u);
  EXPECT_EQ(shard_of(5, 3), 2u);
  EXPECT_EQ(shard_of(5, 0), 0u);  // a nonsense count is one shard, never a division by zero
}

TEST(ReplayShards, PortionsFollowTheSizesAndSumToTheBatch) {
  EXPECT_EQ(shard_portions(64, {100, 100}), (std::vector<std::uint32_t>{32, 32}));
  EXPECT_EQ(shard_portions(64, {300, 100}), (std::vector<std::uint32_t>{48, 16}));
  EXPECT_EQ(shard_portions(64, {1, 0}), (std::vector<std::uint32_t>{64, 0}));  // an empty shard gets nothing
  // Largest remainder: 64 x (1/3, 1/3, 1/3) = 21.33 each: one of them gets the last one.
  EXPECT_EQ(shard_portions(64, {5, 5, 5}), (std::vector<std::uint32_t>{22, 21, 21}));
  EXPECT_EQ(shard_portions(64, {10, 20, 70}), (std::vector<std::uint32_t>{6, 13, 45}));
  // A shard far smaller than the others still gets one (else it would never be sampled, and
  // its rate limiter would stop its actors), taken from the largest part; unless the batch
  // cannot give every shard one.
  EXPECT_EQ(shard_portions(64, {1000000, 1}), (std::vector<std::uint32_t>{63, 1}));
  EXPECT_EQ(shard_portions(64, {1000000, 1, 1}), (std::vector<std::uint32_t>{62, 1, 1}));
  EXPECT_EQ(shard_portions(2, {1000000, 1, 1}), (std::vector<std::uint32_t>{2, 0, 0}));
  EXPECT_TRUE(shard_portions(64, {}).empty());
  for (std::uint32_t batch : {1u, 7u, 64u, 256u, 65536u}) {
    for (const std::vector<std::int64_t>& sizes :
         std::vector<std::vector<std::int64_t>>{{1}, {3, 1}, {0, 9, 0}, {1, 1, 1, 1, 1}, {1000000, 1, 7}}) {
      const auto p = shard_portions(batch, sizes);
      EXPECT_EQ(sum(p), batch) << batch;
      const auto holders = std::count_if(sizes.begin(), sizes.end(), [](std::int64_t n) { return n > 0; });
      for (std::size_t r = 0; r < sizes.size(); ++r) {
        if (sizes[r] == 0) {
          EXPECT_EQ(p[r], 0u);
        } else if (batch >= holders) {
          EXPECT_GE(p[r], 1u) << "every shard that holds anything is asked";
        }
      }
    }
  }
}

TEST(ReplayShards, UnknownOrAllEmptySizesSplitEqually) {
  // Before a shard has answered, each is asked for an equal share (its rate limiter holds the
  // request until it has data), so no shard is left out for ever.
  EXPECT_EQ(shard_portions(64, {-1, -1}), (std::vector<std::uint32_t>{32, 32}));
  EXPECT_EQ(shard_portions(64, {500, -1}), (std::vector<std::uint32_t>{32, 32}));
  EXPECT_EQ(shard_portions(65, {0, 0}), (std::vector<std::uint32_t>{33, 32}));
}

TransitionBatch part(int n, float first, double probability, std::int64_t size) {
  TransitionBatch b;
  b.obs = Eigen::MatrixXf::Constant(2, n, first);
  b.next_obs = Eigen::MatrixXf::Constant(2, n, first + 1);
  b.action = Eigen::MatrixXf::Constant(1, n, first);
  b.reward = Eigen::VectorXf::LinSpaced(n, first, first + static_cast<float>(n - 1));
  b.discount = Eigen::VectorXf::Constant(n, 0.99f);
  for (int j = 0; j < n; ++j) b.keys.push_back(static_cast<Key>(first) * 1000 + static_cast<Key>(j));
  b.probabilities.assign(static_cast<std::size_t>(n), probability);
  b.table_size = size;
  return b;
}

TEST(ReplayShards, MergeLaysPartsSideBySideWithTheProbabilitiesOfTheDraw) {
  const TransitionBatch a = part(3, 1, 1.0 / 300, 300), b = part(1, 5, 1.0 / 100, 100);
  TransitionBatch out;
  ASSERT_EQ(merge_shard_batches({{&a, 3}, {&b, 1}}, out), "");
  ASSERT_EQ(out.size(), 4);
  EXPECT_EQ(out.obs.col(0), a.obs.col(0));
  EXPECT_EQ(out.obs.col(3), b.obs.col(0));
  EXPECT_EQ(out.next_obs.col(3), b.next_obs.col(0));
  EXPECT_FLOAT_EQ(out.reward[2], 3.0f);
  EXPECT_FLOAT_EQ(out.reward[3], 5.0f);
  EXPECT_EQ(out.keys, (std::vector<Key>{1000, 1001, 1002, 5000}));
  EXPECT_EQ(out.table_size, 400);
  // Uniform in each shard, portions in proportion to the sizes: uniform over all 400.
  for (double p : out.probabilities) EXPECT_NEAR(p * static_cast<double>(out.table_size), 1.0, 1e-12);
  // A part asked for nothing is left out.
  ASSERT_EQ(merge_shard_batches({{&a, 3}, {nullptr, 0}}, out), "");
  EXPECT_EQ(out.size(), 3);
  EXPECT_EQ(out.table_size, 300);
}

TEST(ReplayShards, MergeRefusesPartsThatDoNotFit) {
  const TransitionBatch a = part(3, 1, 0.1, 30), b = part(2, 5, 0.1, 20);
  TransitionBatch wide = part(2, 5, 0.1, 20);
  wide.obs = Eigen::MatrixXf::Zero(3, 2);
  TransitionBatch out;
  EXPECT_EQ(merge_shard_batches({}, out), "empty");
  EXPECT_EQ(merge_shard_batches({{&a, 0}}, out), "empty");
  EXPECT_EQ(merge_shard_batches({{&a, 2}}, out), "wrong_sizes");  // not the portion asked for
  EXPECT_EQ(merge_shard_batches({{&a, 3}, {&wide, 2}}, out), "wrong_sizes");
  // Sizes a peer may claim: none above what a shard holds reaches here in the learner, but the
  // merge itself refuses a sum that overflows (the sample_reply fuzz target found it).
  TransitionBatch huge = a, also_huge = b;
  huge.table_size = also_huge.table_size = 6917529027641081866;
  EXPECT_EQ(merge_shard_batches({{&huge, 3}, {&also_huge, 2}}, out), "bad_table_size");
  huge.table_size = 0;
  EXPECT_EQ(merge_shard_batches({{&huge, 3}}, out), "bad_table_size");
  TransitionBatch short_probabilities = b;
  short_probabilities.probabilities.pop_back();
  EXPECT_EQ(merge_shard_batches({{&a, 3}, {&short_probabilities, 2}}, out), "wrong_sizes");
}

// The merged probabilities are the sampling that happened: over many batches drawn from two
// prioritized tables as the learner draws them, each key's frequency per draw matches the
// probability merge_shard_batches() gives it (a brute-force count, not a formula).
TEST(ReplayShards, MergedProbabilitiesMatchWhatPrioritizedShardsSample) {
  replay::TableOptions o;
  o.sampler = "prioritized";
  o.capacity = 1000;
  o.rate_limiter.min_size_to_sample = 1;
  o.rate_limiter.samples_per_insert = 0;  // no ratio: sample freely
  o.seed = 3;
  replay::Table shard0(o);
  o.seed = 4;
  replay::Table shard1(o);
  // 6 items in shard 0, 2 in shard 1, priorities 1..6 and 1..2.
  for (int i = 0; i < 6; ++i) ASSERT_TRUE(shard0.try_insert({{float(i)}, {0}, 0, {0}, 1}, i + 1.0));
  for (int i = 0; i < 2; ++i) ASSERT_TRUE(shard1.try_insert({{float(10 + i)}, {0}, 0, {0}, 1}, i + 1.0));
  const std::uint32_t batch = 8;
  const auto portions = shard_portions(batch, {static_cast<std::int64_t>(shard0.size()), static_cast<std::int64_t>(shard1.size())});
  ASSERT_EQ(portions, (std::vector<std::uint32_t>{6, 2}));
  std::map<float, double> count, probability;
  const int draws = 20000;
  std::vector<SampledItem> s0, s1;
  TransitionBatch b0, b1, out;
  for (int d = 0; d < draws; ++d) {
    s0.clear();
    s1.clear();
    ASSERT_TRUE(shard0.try_sample(portions[0], s0));
    ASSERT_TRUE(shard1.try_sample(portions[1], s1));
    to_batch(s0, b0);
    to_batch(s1, b1);
    ASSERT_EQ(merge_shard_batches({{&b0, portions[0]}, {&b1, portions[1]}}, out), "");
    for (int j = 0; j < out.size(); ++j) {
      count[out.obs(0, j)] += 1;
      probability[out.obs(0, j)] = out.probabilities[static_cast<std::size_t>(j)];
    }
  }
  ASSERT_EQ(count.size(), 8u);
  double total_probability = 0;
  for (const auto& [item, n] : count) {
    // Frequency of the item per pick (draws x batch picks in all).
    const double frequency = n / (static_cast<double>(draws) * batch);
    EXPECT_NEAR(frequency, probability[item], 0.1 * probability[item] + 0.002) << "item " << item;
    total_probability += probability[item];
  }
  EXPECT_NEAR(total_probability, 1.0, 1e-9);  // a distribution over every stored item
  EXPECT_EQ(out.table_size, 8);
}

}  // namespace
}  // namespace ddsrl::core
