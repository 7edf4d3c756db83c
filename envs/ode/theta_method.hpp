// Implicit one-step schemes for stiff systems dy/dt = f(t, y) with a sparse Jacobian:
// the theta method
//   y1 = y0 + dt * [ theta * f(t + dt, y1) + (1 - theta) * f(t, y0) ],
// with theta = 1 backward Euler (first order, L-stable: damps stiff modes) and theta = 1/2
// Crank-Nicolson (second order, A-stable: stiff modes are not damped, they alternate sign).
//
// y1 is found by Newton's method on G(y) = y - y0 - dt [theta f(t+dt, y) + (1-theta) f0] with
// the iteration matrix M = I - theta dt J(t+dt, y). The sparsity pattern of M is analyzed once
// (at construction); for a linear system (constant J) M is also factorized once per dt and
// every step is one solve. For a nonlinear system every Newton iteration refactorizes M's
// values on the analyzed pattern. A step whose Newton iteration does not converge is split in
// two halves, recursively up to kMaxHalvings times, before it throws.
//
// The System type provides (no virtual calls):
//   Eigen::Index size() const;
//   bool linear() const;  // true when J does not depend on t or y
//   void rhs(double t, const Eigen::VectorXd& y, Eigen::VectorXd& dydt) const;
//   // The Jacobian at (t, y), always with the same pattern, which includes the diagonal.
//   void jacobian(double t, const Eigen::VectorXd& y, SparseMatrix& j) const;
// The system must outlive the integrator. Not thread-safe.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <vector>

#include "envs/ode/sparse_solver.hpp"

namespace ddsrl::envs::ode {

struct NewtonOptions {
  double atol = 1e-10;   // convergence: ||delta||_inf <= atol + rtol * ||y||_inf
  double rtol = 1e-10;
  int max_iterations = 12;
};

template <class System>
class ThetaMethod {
 public:
  static constexpr int kMaxHalvings = 10;

  // `solver` is used for M; when null, CHOLMOD is tried first for a linear system (M is SPD
  // for the diffusion operators this is meant for) and KLU is the fallback.
  ThetaMethod(const System& system, double theta, NewtonOptions newton = {},
              std::unique_ptr<SparseSolver> solver = nullptr)
      : system_(system), theta_(theta), newton_(newton), solver_(std::move(solver)) {
    if (!(theta > 0.0 && theta <= 1.0)) throw std::invalid_argument("theta must be in (0, 1]");
    const Eigen::Index n = system_.size();
    for (Eigen::VectorXd* v : {&f0_, &f1_, &residual_, &y_start_}) v->resize(n);
    system_.jacobian(0.0, y_start_.setZero(), jacobian_);
    jacobian_.makeCompressed();
    iteration_ = jacobian_;
    diagonal_.resize(static_cast<std::size_t>(n));
    for (int col = 0; col < n; ++col) {
      diagonal_[col] = -1;
      for (int k = iteration_.outerIndexPtr()[col]; k < iteration_.outerIndexPtr()[col + 1]; ++k) {
        if (iteration_.innerIndexPtr()[k] == col) diagonal_[col] = k;
      }
      if (diagonal_[col] < 0) throw std::invalid_argument("Jacobian pattern lacks the diagonal");
    }
    if (solver_ == nullptr) {
      solver_ = system_.linear() ? make_cholmod_solver() : make_klu_solver();
      fallback_ = system_.linear();
    }
    solver_->analyze(iteration_);
  }

  double theta() const { return theta_; }
  const SparseSolver& solver() const { return *solver_; }
  // Factorizations and Newton iterations since construction (for tests and benchmarks).
  long factorizations() const { return factorizations_; }
  long newton_iterations() const { return newton_iterations_; }

  // Advances y from t to t + dt. Throws std::runtime_error when Newton fails even after
  // kMaxHalvings halvings of the step, or when M is singular.
  void step(double t, Eigen::VectorXd& y, double dt) { step_recursive(t, y, dt, 0); }

 private:
  void step_recursive(double t, Eigen::VectorXd& y, double dt, int depth) {
    y_start_ = y;
    if (try_step(t, y, dt)) return;
    if (depth >= kMaxHalvings) throw std::runtime_error("theta method: Newton did not converge");
    y = y_start_;
    step_recursive(t, y, dt / 2, depth + 1);
    step_recursive(t + dt / 2, y, dt / 2, depth + 1);
  }

  // One Newton solve from y (in place). Returns false if it did not converge.
  bool try_step(double t, Eigen::VectorXd& y, double dt) {
    const double t1 = t + dt;
    system_.rhs(t, y, f0_);
    const Eigen::VectorXd& y0 = y_start_;
    if (system_.linear()) {
      if (dt != factored_dt_) {
        update_iteration_matrix(t1, y, dt);
        factored_dt_ = dt;
      }
      // One Newton step from y0 is exact for a linear system:
      // G(y0) = -dt [theta f(t+dt, y0) + (1-theta) f0], and M delta = -G(y0).
      system_.rhs(t1, y, f1_);
      residual_ = dt * (theta_ * f1_ + (1.0 - theta_) * f0_);
      solver_->solve(residual_);
      y += residual_;
      ++newton_iterations_;
      return true;
    }
    for (int it = 0; it < newton_.max_iterations; ++it) {
      system_.rhs(t1, y, f1_);
      residual_ = y - y0 - dt * (theta_ * f1_ + (1.0 - theta_) * f0_);
      update_iteration_matrix(t1, y, dt);
      solver_->solve(residual_);
      y -= residual_;
      ++newton_iterations_;
      if (!y.allFinite()) return false;
      const double tol = newton_.atol + newton_.rtol * y.lpNorm<Eigen::Infinity>();
      if (residual_.lpNorm<Eigen::Infinity>() <= tol) return true;
    }
    return false;
  }

  // M = I - theta dt J(t, y), written into the analyzed pattern and factorized.
  void update_iteration_matrix(double t, const Eigen::VectorXd& y, double dt) {
    system_.jacobian(t, y, jacobian_);
    const double scale = -theta_ * dt;
    Eigen::Map<Eigen::VectorXd>(iteration_.valuePtr(), iteration_.nonZeros()) =
        scale * Eigen::Map<const Eigen::VectorXd>(jacobian_.valuePtr(), jacobian_.nonZeros());
    for (int k : diagonal_) iteration_.valuePtr()[k] += 1.0;
    ++factorizations_;
    if (solver_->factorize(iteration_)) return;
    if (fallback_) {  // not SPD after all: LU handles any nonsingular M
      fallback_ = false;
      solver_ = make_klu_solver();
      solver_->analyze(iteration_);
      if (solver_->factorize(iteration_)) return;
    }
    throw std::runtime_error("theta method: iteration matrix is singular");
  }

  const System& system_;
  double theta_;
  NewtonOptions newton_;
  std::unique_ptr<SparseSolver> solver_;
  bool fallback_ = false;
  SparseMatrix jacobian_, iteration_;
  std::vector<int> diagonal_;  // index of each diagonal entry in iteration_'s values
  Eigen::VectorXd f0_, f1_, residual_, y_start_;
  double factored_dt_ = 0.0;
  long factorizations_ = 0;
  long newton_iterations_ = 0;
};

// Backward Euler: theta = 1.
template <class System>
ThetaMethod<System> make_backward_euler(const System& s, NewtonOptions newton = {}) {
  return ThetaMethod<System>(s, 1.0, newton);
}
// Crank-Nicolson: theta = 1/2.
template <class System>
ThetaMethod<System> make_crank_nicolson(const System& s, NewtonOptions newton = {}) {
  return ThetaMethod<System>(s, 0.5, newton);
}

}  // namespace ddsrl::envs::ode
