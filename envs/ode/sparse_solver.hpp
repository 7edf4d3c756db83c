// Direct solvers for the sparse linear systems of the implicit integrators, on SuiteSparse.
//
// The life cycle separates what depends only on the sparsity pattern from what depends on the
// values, so an integrator pays for the symbolic analysis once:
//   analyze(A)    once per pattern (fill-reducing ordering, elimination tree),
//   factorize(A)  whenever the values change (Newton iterations) or once for a constant matrix,
//   solve(b)      as often as needed; no allocation after the first call.
// Matrices are Eigen column-major (CSC) SparseMatrix<double> in compressed form; they are
// viewed, never copied, and need not outlive the call. A solver is not thread-safe.
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <memory>
#include <string>

namespace ddsrl::envs::ode {

using SparseMatrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

class SparseSolver {
 public:
  virtual ~SparseSolver() = default;

  // Symbolic analysis of A's pattern. Throws std::runtime_error if A is not square or the
  // library fails. Later factorize() calls must pass the same pattern.
  virtual void analyze(const SparseMatrix& a) = 0;
  // Numeric factorization of A. Returns false when A is singular (KLU) or not positive
  // definite (CHOLMOD); the solver then holds no usable factor.
  virtual bool factorize(const SparseMatrix& a) = 0;
  // Overwrites b with the solution of A x = b, using the last successful factorization.
  virtual void solve(Eigen::Ref<Eigen::VectorXd> b) = 0;
  // "klu" or "cholmod".
  virtual std::string name() const = 0;
};

// Sparse LU with KLU (Davis and Palamadai Natarajan, 2010): any nonsingular matrix.
// Refactorization reuses the first factorization's pivot sequence (klu_refactor), the fast
// path for Newton iterations on a fixed pattern, and falls back to a fresh pivoting
// factorization when that sequence has become unstable.
std::unique_ptr<SparseSolver> make_klu_solver();

// Sparse Cholesky with CHOLMOD (supernodal or simplicial, as CHOLMOD chooses) for symmetric
// positive definite matrices; only the upper triangle of A is read.
std::unique_ptr<SparseSolver> make_cholmod_solver();

}  // namespace ddsrl::envs::ode
