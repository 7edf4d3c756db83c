#include "replay/rate_limiter.hpp"

#include <cmath>
#include <string>

namespace ddsrl::replay {

RateLimiter::RateLimiter(RateLimiterOptions o) : options_(o) {
  if (o.min_size_to_sample < 1) throw std::invalid_argument("rate limiter: min_size_to_sample must be >= 1");
  if (!std::isfinite(o.samples_per_insert) || !std::isfinite(o.error_buffer)) {
    throw std::invalid_argument("rate limiter: samples_per_insert and error_buffer must be finite");
  }
  if (o.samples_per_insert > 0 && 2 * o.error_buffer < o.samples_per_insert + 1) {
    throw std::invalid_argument("rate limiter: error_buffer " + std::to_string(o.error_buffer) +
                                " could deadlock with samples_per_insert " + std::to_string(o.samples_per_insert) +
                                "; it needs 2 * error_buffer >= samples_per_insert + 1");
  }
  const double centre = static_cast<double>(o.min_size_to_sample) * o.samples_per_insert;
  min_diff_ = centre - o.error_buffer;
  max_diff_ = centre + o.error_buffer;
}

bool RateLimiter::can_insert() const {
  if (options_.samples_per_insert <= 0) return true;
  return diff() + options_.samples_per_insert <= max_diff_;
}

bool RateLimiter::can_sample(std::int64_t table_size, std::int64_t count) const {
  if (table_size < options_.min_size_to_sample || table_size == 0) return false;
  if (options_.samples_per_insert <= 0) return true;
  return diff() - static_cast<double>(count) >= min_diff_;
}

}  // namespace ddsrl::replay
