// Explicit (forward) Euler: y(t+dt) = y(t) + dt * f(t, y). First order; stable for stiff
// systems only when dt is below 2 / |largest eigenvalue| (for the heat equation, dx^2 / (2 nu)).
//
// Generic over the state: any Eigen column vector, fixed or dynamic size. The derivative is a
// callable f(double t, const State& y, State& dydt) that writes into dydt.
#pragma once

#include <Eigen/Core>

namespace ddsrl::envs::ode {

template <class State>
class ExplicitEuler {
 public:
  // `size` is needed only for dynamic-size states.
  explicit ExplicitEuler(Eigen::Index size = State::SizeAtCompileTime) : dydt_(sized(size)) {}

  template <class F>
  void step(F&& f, double t, State& y, double dt) {
    f(t, y, dydt_);
    y.noalias() += dt * dydt_;
  }

 private:
  static State sized(Eigen::Index size) {
    State s;
    s.resize(size);
    return s;
  }
  State dydt_;
};

}  // namespace ddsrl::envs::ode
