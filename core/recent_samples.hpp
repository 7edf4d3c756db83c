// The most recent N values of a measurement (a latency per received message) and their
// percentiles: what a Status reports about "lately" without growing with the run. Fixed
// memory, no allocation after construction except in percentile(). Not thread-safe.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace ddsrl::core {

class RecentSamples {
 public:
  explicit RecentSamples(std::size_t capacity) : values_(capacity) {}

  void add(double value) {
    if (values_.empty()) return;
    values_[next_] = value;
    next_ = (next_ + 1) % values_.size();
    count_ = std::min(count_ + 1, values_.size());
  }
  std::size_t size() const { return count_; }

  // The q-quantile (0 <= q <= 1, nearest rank) of the values held; NaN when none are.
  double percentile(double q) const {
    if (count_ == 0) return NAN;
    std::vector<double> v(values_.begin(), values_.begin() + static_cast<std::ptrdiff_t>(count_));
    const auto k = static_cast<std::size_t>(std::clamp(q, 0.0, 1.0) * static_cast<double>(count_ - 1) + 0.5);
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
    return v[k];
  }

 private:
  std::vector<double> values_;
  std::size_t next_ = 0, count_ = 0;
};

}  // namespace ddsrl::core
