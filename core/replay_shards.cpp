#include "core/replay_shards.hpp"

#include <algorithm>
#include <limits>
#include <numeric>
#include <string>

namespace ddsrl::core {

std::vector<std::uint32_t> shard_portions(std::uint32_t batch, const std::vector<std::int64_t>& sizes) {
  const std::size_t n = sizes.size();
  std::vector<std::uint32_t> out(n, 0);
  if (n == 0) return out;
  const bool all_known = std::all_of(sizes.begin(), sizes.end(), [](std::int64_t s) { return s >= 0; });
  std::vector<double> weight(n);
  for (std::size_t r = 0; r < n; ++r) weight[r] = all_known ? static_cast<double>(sizes[r]) : 1.0;
  const double total = std::accumulate(weight.begin(), weight.end(), 0.0);
  if (total <= 0) {
    // Every shard known and empty: ask each for an equal share (its rate limiter holds the
    // request until it has data), as before anything was known.
    return shard_portions(batch, std::vector<std::int64_t>(n, -1));
  }
  std::vector<double> remainder(n);
  std::uint32_t given = 0;
  for (std::size_t r = 0; r < n; ++r) {
    const double exact = static_cast<double>(batch) * weight[r] / total;
    out[r] = static_cast<std::uint32_t>(exact);
    remainder[r] = exact - out[r];
    given += out[r];
  }
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return remainder[a] > remainder[b]; });
  for (std::size_t i = 0; given < batch; i = (i + 1) % n) {
    if (weight[order[i]] <= 0) continue;  // a shard that holds nothing gets nothing
    ++out[order[i]];
    ++given;
  }
  // Every shard that holds anything is asked for at least one, taken from the largest part: a
  // small shard left out would never be sampled, and its rate limiter would then stop its
  // actors for good (samples per insert).
  const auto holders = static_cast<std::uint32_t>(std::count_if(weight.begin(), weight.end(), [](double w) { return w > 0; }));
  if (batch >= holders) {
    for (std::size_t r = 0; r < n; ++r) {
      if (weight[r] <= 0 || out[r] > 0) continue;
      *std::max_element(out.begin(), out.end()) -= 1;
      out[r] = 1;
    }
  }
  return out;
}

std::string merge_shard_batches(const std::vector<ShardPart>& parts, TransitionBatch& out) {
  Eigen::Index total = 0, obs_dim = -1, action_dim = -1;
  for (const ShardPart& p : parts) {
    if (p.batch == nullptr || p.portion == 0) continue;
    if (p.batch->size() != static_cast<int>(p.portion)) return "wrong_sizes";
    if (obs_dim < 0) {
      obs_dim = p.batch->obs.rows();
      action_dim = p.batch->action.rows();
    }
    const TransitionBatch& b = *p.batch;
    const Eigen::Index n = p.portion;
    if (b.obs.rows() != obs_dim || b.next_obs.rows() != obs_dim || b.action.rows() != action_dim || b.obs.cols() != n ||
        b.next_obs.cols() != n || b.action.cols() != n || b.discount.size() != n || b.probabilities.size() != p.portion ||
        b.keys.size() != p.portion) {
      return "wrong_sizes";
    }
    total += p.portion;
  }
  if (total == 0) return "empty";
  // The sizes a learner merges are each checked against a shard's capacity; here only that
  // their sum is a size at all (a peer's reply may claim anything).
  std::int64_t sizes = 0;
  for (const ShardPart& p : parts) {
    if (p.batch == nullptr || p.portion == 0) continue;
    if (p.batch->table_size <= 0 || p.batch->table_size > std::numeric_limits<std::int64_t>::max() - sizes) {
      return "bad_table_size";
    }
    sizes += p.batch->table_size;
  }
  out.obs.resize(obs_dim, total);
  out.next_obs.resize(obs_dim, total);
  out.action.resize(action_dim, total);
  out.reward.resize(total);
  out.discount.resize(total);
  out.keys.clear();
  out.probabilities.clear();
  out.table_size = 0;
  Eigen::Index at = 0;
  for (const ShardPart& p : parts) {
    if (p.batch == nullptr || p.portion == 0) continue;
    const TransitionBatch& b = *p.batch;
    const Eigen::Index n = p.portion;
    out.obs.middleCols(at, n) = b.obs;
    out.next_obs.middleCols(at, n) = b.next_obs;
    out.action.middleCols(at, n) = b.action;
    out.reward.segment(at, n) = b.reward;
    out.discount.segment(at, n) = b.discount;
    out.keys.insert(out.keys.end(), b.keys.begin(), b.keys.end());
    const double share = static_cast<double>(n) / static_cast<double>(total);
    for (double q : b.probabilities) out.probabilities.push_back(share * q);
    out.table_size += b.table_size;
    at += n;
  }
  return "";
}

}  // namespace ddsrl::core
