// CHOLMOD behind the SparseSolver interface (see sparse_solver.hpp).
#include <cholmod.h>

#include <cstring>
#include <stdexcept>

#include "envs/ode/sparse_solver.hpp"

namespace ddsrl::envs::ode {
namespace {

class CholmodSolver final : public SparseSolver {
 public:
  CholmodSolver() {
    cholmod_start(&common_);
    common_.print = 0;     // errors come back as statuses, not printed
    common_.error_handler = nullptr;
  }
  ~CholmodSolver() override {
    release();
    cholmod_finish(&common_);
  }
  CholmodSolver(const CholmodSolver&) = delete;
  CholmodSolver& operator=(const CholmodSolver&) = delete;

  void analyze(const SparseMatrix& a) override {
    if (a.rows() != a.cols() || !a.isCompressed()) {
      throw std::runtime_error("cholmod: matrix must be square and compressed");
    }
    release();
    cholmod_sparse view = view_of(a);
    factor_ = cholmod_analyze(&view, &common_);
    if (factor_ == nullptr) throw std::runtime_error("cholmod_analyze failed");
  }

  bool factorize(const SparseMatrix& a) override {
    if (factor_ == nullptr) throw std::runtime_error("cholmod: factorize before analyze");
    cholmod_sparse view = view_of(a);
    // A matrix that is not positive definite still "succeeds" with a warning status and a
    // partial factor (minor < n): treat both as failure.
    factorized_ = cholmod_factorize(&view, factor_, &common_) && common_.status == CHOLMOD_OK &&
                  factor_->minor == factor_->n && positive_pivots();
    return factorized_;
  }

  void solve(Eigen::Ref<Eigen::VectorXd> b) override {
    if (!factorized_) throw std::runtime_error("cholmod: solve without a factorization");
    cholmod_dense rhs{};
    rhs.nrow = static_cast<size_t>(b.size());
    rhs.ncol = 1;
    rhs.nzmax = rhs.nrow;
    rhs.d = rhs.nrow;
    rhs.x = b.data();
    rhs.xtype = CHOLMOD_REAL;
    rhs.dtype = CHOLMOD_DOUBLE;
    // cholmod_solve2 keeps x, y and e between calls: no allocation after the first solve.
    if (!cholmod_solve2(CHOLMOD_A, factor_, &rhs, nullptr, &x_, nullptr, &y_, &e_, &common_)) {
      throw std::runtime_error("cholmod_solve2 failed");
    }
    std::memcpy(b.data(), x_->x, sizeof(double) * rhs.nrow);
  }

  std::string name() const override { return "cholmod"; }

 private:
  // CHOLMOD's simplicial LDL' (its default for sparse, banded matrices, and about twice as
  // fast as LL' here) succeeds on indefinite matrices too. D is the first entry of each column
  // of L; all of it positive means the matrix was positive definite.
  bool positive_pivots() const {
    if (factor_->is_super || factor_->is_ll) return true;  // LL' already checked definiteness
    const int* p = static_cast<const int*>(factor_->p);
    const double* x = static_cast<const double*>(factor_->x);
    for (size_t j = 0; j < factor_->n; ++j) {
      if (!(x[p[j]] > 0.0)) return false;
    }
    return true;
  }

  // A CHOLMOD header over Eigen's arrays; stype 1 reads the upper triangle only.
  static cholmod_sparse view_of(const SparseMatrix& a) {
    cholmod_sparse s{};
    s.nrow = static_cast<size_t>(a.rows());
    s.ncol = static_cast<size_t>(a.cols());
    s.nzmax = static_cast<size_t>(a.nonZeros());
    s.p = const_cast<int*>(a.outerIndexPtr());
    s.i = const_cast<int*>(a.innerIndexPtr());
    s.x = const_cast<double*>(a.valuePtr());
    s.stype = 1;
    s.itype = CHOLMOD_INT;
    s.xtype = CHOLMOD_REAL;
    s.dtype = CHOLMOD_DOUBLE;
    s.sorted = 1;
    s.packed = 1;
    return s;
  }

  void release() {
    if (factor_ != nullptr) cholmod_free_factor(&factor_, &common_);
    for (cholmod_dense** d : {&x_, &y_, &e_}) {
      if (*d != nullptr) cholmod_free_dense(d, &common_);
    }
    factorized_ = false;
  }

  cholmod_common common_{};
  cholmod_factor* factor_ = nullptr;
  cholmod_dense* x_ = nullptr;
  cholmod_dense* y_ = nullptr;
  cholmod_dense* e_ = nullptr;
  bool factorized_ = false;
};

}  // namespace

std::unique_ptr<SparseSolver> make_cholmod_solver() { return std::make_unique<CholmodSolver>(); }

}  // namespace ddsrl::envs::ode
