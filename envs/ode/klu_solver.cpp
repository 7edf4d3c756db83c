// KLU behind the SparseSolver interface (see sparse_solver.hpp).
#include <klu.h>

#include <stdexcept>

#include "envs/ode/sparse_solver.hpp"

namespace ddsrl::envs::ode {
namespace {

class KluSolver final : public SparseSolver {
 public:
  KluSolver() { klu_defaults(&common_); }
  ~KluSolver() override { release(); }
  KluSolver(const KluSolver&) = delete;
  KluSolver& operator=(const KluSolver&) = delete;

  void analyze(const SparseMatrix& a) override {
    if (a.rows() != a.cols() || !a.isCompressed()) {
      throw std::runtime_error("klu: matrix must be square and compressed");
    }
    release();
    n_ = static_cast<int>(a.rows());
    symbolic_ = klu_analyze(n_, const_cast<int*>(a.outerIndexPtr()),
                            const_cast<int*>(a.innerIndexPtr()), &common_);
    if (symbolic_ == nullptr) throw std::runtime_error("klu_analyze failed");
  }

  bool factorize(const SparseMatrix& a) override {
    if (symbolic_ == nullptr) throw std::runtime_error("klu: factorize before analyze");
    int* ap = const_cast<int*>(a.outerIndexPtr());
    int* ai = const_cast<int*>(a.innerIndexPtr());
    double* ax = const_cast<double*>(a.valuePtr());
    if (numeric_ != nullptr) {
      // Same pivots as last time; check the reciprocal pivot growth before trusting it.
      if (klu_refactor(ap, ai, ax, symbolic_, numeric_, &common_) &&
          klu_rgrowth(ap, ai, ax, symbolic_, numeric_, &common_) && common_.rgrowth > 1e-8) {
        return true;
      }
      klu_free_numeric(&numeric_, &common_);
    }
    numeric_ = klu_factor(ap, ai, ax, symbolic_, &common_);
    return numeric_ != nullptr && common_.status == KLU_OK;
  }

  void solve(Eigen::Ref<Eigen::VectorXd> b) override {
    if (numeric_ == nullptr) throw std::runtime_error("klu: solve without a factorization");
    klu_solve(symbolic_, numeric_, n_, 1, b.data(), &common_);
  }

  std::string name() const override { return "klu"; }

 private:
  void release() {
    if (numeric_ != nullptr) klu_free_numeric(&numeric_, &common_);
    if (symbolic_ != nullptr) klu_free_symbolic(&symbolic_, &common_);
  }

  klu_common common_{};
  klu_symbolic* symbolic_ = nullptr;
  klu_numeric* numeric_ = nullptr;
  int n_ = 0;
};

}  // namespace

std::unique_ptr<SparseSolver> make_klu_solver() { return std::make_unique<KluSolver>(); }

}  // namespace ddsrl::envs::ode
