// Adaptive Dormand-Prince 5(4) (Dormand and Prince, 1980; the tableau and step-size control of
// Hairer, Norsett and Wanner, "Solving ODEs I", II.4-5). Advances with the fifth-order solution
// and controls the step with the embedded fourth-order estimate, so that the local error per
// step satisfies  sqrt(mean_i (err_i / (atol + rtol * max|y_i|))^2) <= 1.
// First-same-as-last: an accepted step's last stage is the next step's first.
//
// Generic over the state: any Eigen column vector. f(double t, const State& y, State& dydt).
// All stages are members; integrate() allocates nothing. Not thread-safe.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace ddsrl::envs::ode {

struct DormandPrinceOptions {
  double atol = 1e-8;
  double rtol = 1e-8;
  double max_step = std::numeric_limits<double>::infinity();
  int max_steps = 1'000'000;  // per integrate() call; beyond it integrate() throws
};

struct DormandPrinceStats {
  long accepted = 0;
  long rejected = 0;
  long evaluations = 0;
};

template <class State>
class DormandPrince {
 public:
  explicit DormandPrince(DormandPrinceOptions options = {},
                         Eigen::Index size = State::SizeAtCompileTime)
      : options_(options) {
    for (State* s : {&k1_, &k2_, &k3_, &k4_, &k5_, &k6_, &k7_, &tmp_, &y5_, &err_}) s->resize(size);
  }

  const DormandPrinceOptions& options() const { return options_; }
  // Counters since construction.
  const DormandPrinceStats& stats() const { return stats_; }

  // Advances y from t0 to t1 (t1 > t0) with as many adaptive steps as the tolerances need.
  // The last step size is remembered, so repeated calls over short intervals stay cheap.
  // Throws std::runtime_error if max_steps is exceeded or the step underflows.
  template <class F>
  void integrate(F&& f, double t0, double t1, State& y) {
    double t = t0;
    f(t, y, k1_);
    ++stats_.evaluations;
    double h = h_ > 0.0 ? h_ : initial_step(f, t, y, t1 - t0);
    for (int n = 0; t < t1; ++n) {
      if (n >= options_.max_steps) throw std::runtime_error("Dormand-Prince: too many steps");
      const bool last = t + h >= t1;
      const double step = last ? t1 - t : h;
      const double err = try_step(f, t, y, step);
      if (err <= 1.0) {
        ++stats_.accepted;
        t = last ? t1 : t + step;
        y = y5_;
        k1_ = k7_;  // FSAL
      } else {
        ++stats_.rejected;
      }
      // Standard controller with safety factor 0.9, growth limited to [0.2, 5].
      const double factor = err == 0.0 ? 5.0 : std::clamp(0.9 * std::pow(err, -0.2), 0.2, 5.0);
      const double next = std::min(step * factor, options_.max_step);
      // Keep the unclipped size when the last step was cut short to hit t1.
      if (!(last && err <= 1.0)) h = next;
      if (h < 1e-14 * std::max(1.0, std::abs(t))) {
        throw std::runtime_error("Dormand-Prince: step size underflow");
      }
    }
    h_ = h;
  }

 private:
  // One trial step of size h from (t, y) with k1_ = f(t, y); fills y5_ and k7_ and returns the
  // scaled error norm.
  template <class F>
  double try_step(F&& f, double t, const State& y, double h) {
    tmp_ = y + h * (a21 * k1_);
    f(t + c2 * h, tmp_, k2_);
    tmp_ = y + h * (a31 * k1_ + a32 * k2_);
    f(t + c3 * h, tmp_, k3_);
    tmp_ = y + h * (a41 * k1_ + a42 * k2_ + a43 * k3_);
    f(t + c4 * h, tmp_, k4_);
    tmp_ = y + h * (a51 * k1_ + a52 * k2_ + a53 * k3_ + a54 * k4_);
    f(t + c5 * h, tmp_, k5_);
    tmp_ = y + h * (a61 * k1_ + a62 * k2_ + a63 * k3_ + a64 * k4_ + a65 * k5_);
    f(t + h, tmp_, k6_);
    y5_ = y + h * (b1 * k1_ + b3 * k3_ + b4 * k4_ + b5 * k5_ + b6 * k6_);
    f(t + h, y5_, k7_);
    stats_.evaluations += 6;
    err_ = h * (e1 * k1_ + e3 * k3_ + e4 * k4_ + e5 * k5_ + e6 * k6_ + e7 * k7_);
    const auto scale = options_.atol + options_.rtol * y.cwiseAbs().cwiseMax(y5_.cwiseAbs()).array();
    const double norm = std::sqrt((err_.array() / scale).square().mean());
    return std::isfinite(norm) ? norm : std::numeric_limits<double>::infinity();
  }

  // Hairer's starting step: make the first Euler step's change small relative to the tolerance.
  template <class F>
  double initial_step(F&& f, double t, const State& y, double span) {
    const auto scale = options_.atol + options_.rtol * y.cwiseAbs().array();
    const double d0 = std::sqrt((y.array() / scale).square().mean());
    const double d1 = std::sqrt((k1_.array() / scale).square().mean());
    double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
    h0 = std::min(h0, span);
    tmp_ = y + h0 * k1_;
    f(t + h0, tmp_, k2_);
    ++stats_.evaluations;
    const double d2 = std::sqrt(((k2_ - k1_).array() / scale).square().mean()) / h0;
    const double h1 = std::max(d1, d2) <= 1e-15 ? std::max(1e-6, h0 * 1e-3)
                                                : std::pow(0.01 / std::max(d1, d2), 0.2);
    return std::min({100.0 * h0, h1, options_.max_step, span});
  }

  static constexpr double c2 = 1.0 / 5, c3 = 3.0 / 10, c4 = 4.0 / 5, c5 = 8.0 / 9;
  static constexpr double a21 = 1.0 / 5;
  static constexpr double a31 = 3.0 / 40, a32 = 9.0 / 40;
  static constexpr double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
  static constexpr double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561,
                          a54 = -212.0 / 729;
  static constexpr double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247,
                          a64 = 49.0 / 176, a65 = -5103.0 / 18656;
  static constexpr double b1 = 35.0 / 384, b3 = 500.0 / 1113, b4 = 125.0 / 192,
                          b5 = -2187.0 / 6784, b6 = 11.0 / 84;
  // e = b (fifth order) - b* (embedded fourth order).
  static constexpr double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920,
                          e5 = -17253.0 / 339200, e6 = 22.0 / 525, e7 = -1.0 / 40;

  DormandPrinceOptions options_;
  DormandPrinceStats stats_;
  double h_ = 0.0;
  State k1_, k2_, k3_, k4_, k5_, k6_, k7_, tmp_, y5_, err_;
};

}  // namespace ddsrl::envs::ode
