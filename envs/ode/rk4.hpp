// The classical fourth-order Runge-Kutta method, one fixed step:
//   k1 = f(t, y), k2 = f(t + dt/2, y + dt/2 k1), k3 = f(t + dt/2, y + dt/2 k2),
//   k4 = f(t + dt, y + dt k3),  y(t+dt) = y + dt/6 (k1 + 2 k2 + 2 k3 + k4).
// The sums are evaluated in exactly this order, which is also the order of Gymnasium's rk4().
//
// Generic over the state: any Eigen column vector. f(double t, const State& y, State& dydt).
// The stages are members, so a step allocates nothing.
#pragma once

#include <Eigen/Core>

namespace ddsrl::envs::ode {

template <class State>
class Rk4 {
 public:
  explicit Rk4(Eigen::Index size = State::SizeAtCompileTime) {
    k1_.resize(size);
    k2_.resize(size);
    k3_.resize(size);
    k4_.resize(size);
    tmp_.resize(size);
  }

  template <class F>
  void step(F&& f, double t, State& y, double dt) {
    const double half = dt / 2.0;
    f(t, y, k1_);
    tmp_ = y + half * k1_;
    f(t + half, tmp_, k2_);
    tmp_ = y + half * k2_;
    f(t + half, tmp_, k3_);
    tmp_ = y + dt * k3_;
    f(t + dt, tmp_, k4_);
    y = y + dt / 6.0 * (k1_ + 2.0 * k2_ + 2.0 * k3_ + k4_);
  }

 private:
  State k1_, k2_, k3_, k4_, tmp_;
};

}  // namespace ddsrl::envs::ode
