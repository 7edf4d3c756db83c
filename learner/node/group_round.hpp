// How a member of a learner group (learner_group.hpp) combines one round's parts into the
// round's result. Pure (no DDS): every member that runs it on the same parts, in the same order,
// gets the same bits (which parts: learner_group's membership, which follows the coordinator's
// list); and the parts' intake can be fuzzed without a participant.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "idl/ddsrl.h"
#include "learner/gradient_sync.hpp"

namespace ddsrl::learner {

// A member's part of a round: its Gradient, or (message null) this learner's own values.
struct RoundPart {
  std::uint32_t index = 0;
  const msg::Gradient* message = nullptr;
};

// Which parts were left out of the result, and why (member indices, in index order).
struct RoundOutcome {
  std::vector<std::uint32_t> other_weights;  // a fingerprint other than the reference's
  std::vector<std::uint32_t> malformed;      // another operation or length, or floats and values both
  std::vector<std::uint32_t> nonfinite;      // a value that is NaN or infinite
  std::size_t combined = 0;                  // parts in the result
  // Non-empty when the reference's own part cannot be combined with this learner's (another
  // operation or length): this learner's update is not the group's, it cannot be a member.
  std::string expelled;
};

// Combines `parts` (index order, this learner's own among them: values `own`, fingerprint
// `own_fingerprint`) into `result` (own.size() values) as `op`: sums and maxima in index order,
// means over the parts combined. The part of member `reference` (the coordinator; it must be
// among `parts`) sets the group's fingerprint, operation and length: a part that differs from
// it is left out, and so is one with a value that is not finite (it would poison every member's
// weights), this learner's own included, so that every member leaves out the same. When no
// part is left, every result value is NaN (as one learner's would be). `result` is unspecified
// when `expelled` is set.
RoundOutcome combine_round(GradientSync::Op op, std::span<const double> own, std::uint64_t own_fingerprint,
                           std::uint32_t reference, std::span<const RoundPart> parts, std::vector<double>& result);

}  // namespace ddsrl::learner
