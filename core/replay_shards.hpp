// Replay shards (`fleet.replay_shards`): R replay processes, each the whole replay for the
// actors that hash to it. What every role must agree on lives here: which shard an actor's
// stream goes to, how a learner splits one batch over the shards, and how the parts become one
// batch whose importance weights are those of the way it was drawn.
//
// Why sizes and not priorities: as Ape-X's and Reverb's clients do, a batch draws from each
// shard in proportion to the transitions it holds, so every stored transition has the same
// chance of being picked whichever shard holds it (uniform sampling stays uniform). Within a
// shard, its own sampler decides (uniform or prioritized); the probability of a pick is then
// (portion_r / B) x p_r(i), and that is what merge_shard_batches() records, so a learner's
// importance weights (N x P(i))^-beta correct for exactly the sampling that happened.
#pragma once

#include <cstdint>
#include <vector>

#include "core/transition.hpp"

namespace ddsrl::core {

// The most shards a fleet may have: each is a process and a participant on the domain.
constexpr int kMaxReplayShards = 16;

// The shard that takes actor `actor`'s experience: actor mod shards. Every actor of a fleet
// with at least as many actors as shards thus feeds one shard, and every shard has an actor.
// `shards` must be at least 1.
inline std::uint32_t shard_of(std::uint32_t actor, int shards) {
  return actor % static_cast<std::uint32_t>(shards < 1 ? 1 : shards);
}

// One shard's share of `n` (a buffer's capacity, a warm-up): n / shards rounded up, so that the
// shards together hold at least n. `shards` must be at least 1.
inline std::int64_t shard_share(std::int64_t n, int shards) { return (n + shards - 1) / shards; }

// How many of a batch of `batch` transitions to draw from each shard, given the sizes the
// shards last reported (`sizes[r]`; negative: not known yet). Proportional to the sizes, rounded
// by largest remainder so that the portions sum to `batch` exactly (ties to the lower shard),
// and every shard of a size above 0 gets at least 1 when the batch has room for that (a small
// shard is never left out for good). While any size is unknown, or every one is 0, an equal
// split (the same rounding), so that a shard not yet heard from is asked too. Otherwise a shard
// of size 0 gets nothing. Empty `sizes`: empty result.
std::vector<std::uint32_t> shard_portions(std::uint32_t batch, const std::vector<std::int64_t>& sizes);

// One shard's part of a batch: what it sampled, and the portion it was asked for out of
// `batch` in all.
struct ShardPart {
  const TransitionBatch* batch = nullptr;
  std::uint32_t portion = 0;
};

// Lays the parts side by side into `out` (part 0's columns first) with the probabilities of the
// whole draw: p(i) = portion / total x the shard's own p(i), and table_size the sum of the
// shards'. Parts with portion 0 are left out. Returns "" on success, or why the parts do not
// fit together ("empty": no part; "wrong_sizes": a part whose columns, rewards, discounts,
// keys or probabilities are not its portion, or of another observation or action width than
// the first; "bad_table_size": a size of 0 or less, or sizes whose sum overflows), leaving
// `out` unspecified.
std::string merge_shard_batches(const std::vector<ShardPart>& parts, TransitionBatch& out);

}  // namespace ddsrl::core
