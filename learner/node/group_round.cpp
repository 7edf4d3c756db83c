#include "learner/node/group_round.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ddsrl::learner {
namespace {

// A part's values, whichever precision it came in (single when exactly floats, learner_group).
struct Values {
  const msg::Gradient* g;
  std::span<const double> own;
  std::size_t size() const { return g == nullptr ? own.size() : g->floats().size() + g->values().size(); }
  double operator[](std::size_t i) const {
    if (g == nullptr) return own[i];
    return g->floats().empty() ? g->values()[i] : static_cast<double>(g->floats()[i]);
  }
};

bool well_formed(const msg::Gradient& g, std::uint8_t op, std::size_t n) {
  return g.op() == op && g.floats().size() + g.values().size() == n && (g.floats().empty() || g.values().empty());
}

bool finite(const Values& v) {
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) return false;
  }
  return true;
}

}  // namespace

RoundOutcome combine_round(GradientSync::Op op, std::span<const double> own, std::uint64_t own_fingerprint,
                           std::uint32_t reference, std::span<const RoundPart> parts, std::vector<double>& result) {
  RoundOutcome out;
  const auto code = static_cast<std::uint8_t>(op);
  const std::size_t n = own.size();
  // The reference's fingerprint (the caller has checked ours against it: a member with other
  // weights is no member), and its operation and length against ours.
  std::uint64_t reference_fingerprint = own_fingerprint;
  for (const RoundPart& p : parts) {
    if (p.index != reference || p.message == nullptr) continue;
    if (!well_formed(*p.message, code, n)) {
      out.expelled = "learner " + std::to_string(p.index) + ", the group's coordinator, combined " +
                     std::to_string(p.message->floats().size() + p.message->values().size()) +
                     " values with operation " + std::to_string(p.message->op()) + ", this learner " + std::to_string(n) +
                     " with operation " + std::to_string(static_cast<int>(code)) + ": this learner's update is not the group's";
      return out;
    }
    reference_fingerprint = p.message->weights_hash();
  }
  result.assign(n, std::numeric_limits<double>::quiet_NaN());
  for (const RoundPart& p : parts) {
    if (p.message != nullptr) {
      if (p.message->weights_hash() != reference_fingerprint) {
        out.other_weights.push_back(p.index);
        continue;
      }
      if (!well_formed(*p.message, code, n)) {
        out.malformed.push_back(p.index);
        continue;
      }
    }
    const Values v{p.message, own};
    if (!finite(v)) {
      out.nonfinite.push_back(p.index);
      continue;
    }
    for (std::size_t i = 0; i < n; ++i) {
      result[i] = out.combined == 0 ? v[i] : op == GradientSync::Op::kMax ? std::max(result[i], v[i]) : result[i] + v[i];
    }
    ++out.combined;
  }
  if (op == GradientSync::Op::kMean && out.combined > 0) {
    for (double& x : result) x /= static_cast<double>(out.combined);
  }
  return out;
}

}  // namespace ddsrl::learner
