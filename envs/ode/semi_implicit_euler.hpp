// Semi-implicit (symplectic) Euler for second-order systems q'' = a(t, q, q'): the velocity is
// advanced first and the position uses the new velocity,
//   v(t+dt) = v + dt * a(t, q, v),   q(t+dt) = q + dt * v(t+dt).
// First order like explicit Euler, but it does not pump energy into oscillators.
//
// The state is [q; v], two halves of equal length (any Eigen column vector of even size). The
// acceleration is a callable a(double t, const State& y, Accel& out) where Accel holds the
// second half only (an Eigen vector of half the size).
#pragma once

#include <Eigen/Core>

namespace ddsrl::envs::ode {

template <class State>
class SemiImplicitEuler {
 public:
  static constexpr int kHalf =
      State::SizeAtCompileTime == Eigen::Dynamic ? Eigen::Dynamic : State::SizeAtCompileTime / 2;
  using Accel = Eigen::Matrix<double, kHalf, 1>;

  explicit SemiImplicitEuler(Eigen::Index size = State::SizeAtCompileTime) {
    accel_.resize(size / 2);
  }

  template <class A>
  void step(A&& a, double t, State& y, double dt) {
    const Eigen::Index m = accel_.size();
    a(t, y, accel_);
    y.tail(m).noalias() += dt * accel_;
    y.head(m).noalias() += dt * y.tail(m);
  }

 private:
  Accel accel_;
};

}  // namespace ddsrl::envs::ode
