// Policy heads over batches (one sample per column): a categorical distribution from logits
// and a diagonal Gaussian with a state-independent log standard deviation. Each function
// states what it computes; gradients are with respect to the head's inputs (logits, mean,
// log_std), for the learners to pass back through the network. Templated on the scalar so the
// tests can check them in double. Pure functions: thread-safe.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <numbers>
#include <random>
#include <span>

namespace ddsrl::core::nn {

template <class Scalar>
using Mat = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
template <class Scalar>
using Vec = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
template <class Scalar>
using RowVec = Eigen::Matrix<Scalar, 1, Eigen::Dynamic>;

// ---- Categorical over A actions; logits A x B. ----

// log softmax per column, computed stably.
template <class Scalar>
void log_softmax(const Mat<Scalar>& logits, Mat<Scalar>& logp) {
  const RowVec<Scalar> max = logits.colwise().maxCoeff();
  logp = logits.rowwise() - max;
  const RowVec<Scalar> lse = logp.array().exp().colwise().sum().log();
  logp.rowwise() -= lse;
}

// log pi(a_b | s_b) for each column b.
template <class Scalar>
Vec<Scalar> categorical_log_prob(const Mat<Scalar>& logp, std::span<const int> actions) {
  Vec<Scalar> out(logp.cols());
  for (Eigen::Index b = 0; b < logp.cols(); ++b) out[b] = logp(actions[b], b);
  return out;
}

// -sum_a p log p per column.
template <class Scalar>
Vec<Scalar> categorical_entropy(const Mat<Scalar>& logp) {
  return -(logp.array().exp() * logp.array()).colwise().sum().transpose();
}

// d/dlogits of sum_b w_b log pi(a_b) + c_b H_b: column b is
// w_b (onehot(a_b) - p_b) - c_b p_b (log p_b + H_b).
template <class Scalar>
void categorical_grad(const Mat<Scalar>& logp, std::span<const int> actions, const Vec<Scalar>& w,
                      const Vec<Scalar>& c, Mat<Scalar>& dlogits) {
  const Mat<Scalar> p = logp.array().exp();
  const Vec<Scalar> h = categorical_entropy(logp);
  dlogits.resize(logp.rows(), logp.cols());
  for (Eigen::Index b = 0; b < logp.cols(); ++b) {
    dlogits.col(b) = -w[b] * p.col(b) - c[b] * (p.col(b).array() * (logp.col(b).array() + h[b])).matrix();
    dlogits(actions[b], b) += w[b];
  }
}

// KL(old || new) per column.
template <class Scalar>
Vec<Scalar> categorical_kl(const Mat<Scalar>& logp_old, const Mat<Scalar>& logp_new) {
  return (logp_old.array().exp() * (logp_old - logp_new).array()).colwise().sum().transpose();
}

// The Fisher information of the categorical w.r.t. its logits applied to u (A x B), per
// column: diag(p) u - p (p^T u). It is the Hessian of KL(old || new) at new = old.
template <class Scalar>
void categorical_fisher_apply(const Mat<Scalar>& logp, const Mat<Scalar>& u, Mat<Scalar>& out) {
  const Mat<Scalar> p = logp.array().exp();
  const RowVec<Scalar> pu = (p.array() * u.array()).colwise().sum();
  out = p.array() * (u.rowwise() - pu).array();
}

// Samples one action per column.
template <class Scalar>
void categorical_sample(const Mat<Scalar>& logp, std::mt19937_64& rng, std::span<int> actions) {
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (Eigen::Index b = 0; b < logp.cols(); ++b) {
    double u = uniform(rng), acc = 0.0;
    int a = static_cast<int>(logp.rows()) - 1;
    for (Eigen::Index i = 0; i < logp.rows(); ++i) {
      acc += std::exp(static_cast<double>(logp(i, b)));
      if (u < acc) {
        a = static_cast<int>(i);
        break;
      }
    }
    actions[b] = a;
  }
}

// ---- Diagonal Gaussian; mean A x B, log_std A (shared by all states). ----

template <class Scalar>
Vec<Scalar> gaussian_log_prob(const Mat<Scalar>& mean, const Vec<Scalar>& log_std, const Mat<Scalar>& actions) {
  const Scalar half_log_2pi = Scalar(0.5 * std::log(2 * std::numbers::pi));
  const Mat<Scalar> z = ((actions - mean).array().colwise() / log_std.array().exp()).matrix();
  return (-Scalar(0.5) * z.array().square().colwise().sum()).transpose().array() - log_std.sum() -
         half_log_2pi * Scalar(mean.rows());
}

// The same for every state: sum_i (log_std_i + 0.5 log(2 pi e)).
template <class Scalar>
Scalar gaussian_entropy(const Vec<Scalar>& log_std) {
  return log_std.sum() + Scalar(0.5 * std::log(2 * std::numbers::pi * std::numbers::e)) * Scalar(log_std.size());
}

// d/dmean and d/dlog_std of sum_b w_b log pi(a_b | s_b).
template <class Scalar>
void gaussian_grad(const Mat<Scalar>& mean, const Vec<Scalar>& log_std, const Mat<Scalar>& actions,
                   const Vec<Scalar>& w, Mat<Scalar>& dmean, Vec<Scalar>& dlog_std) {
  const Vec<Scalar> inv_var = (-2 * log_std).array().exp();
  const Mat<Scalar> diff = actions - mean;
  dmean = (diff.array().colwise() * inv_var.array()).rowwise() * w.transpose().array();
  dlog_std = (((diff.array().square().colwise() * inv_var.array()) - Scalar(1)).rowwise() *
              w.transpose().array()).rowwise().sum();
}

// KL(old || new) per column.
template <class Scalar>
Vec<Scalar> gaussian_kl(const Mat<Scalar>& mean_old, const Vec<Scalar>& log_std_old, const Mat<Scalar>& mean_new,
                        const Vec<Scalar>& log_std_new) {
  const Vec<Scalar> var_old = (2 * log_std_old).array().exp(), var_new = (2 * log_std_new).array().exp();
  const Vec<Scalar> constant =
      (log_std_new - log_std_old).array() + var_old.array() / (2 * var_new.array()) - Scalar(0.5);
  const Mat<Scalar> d = mean_old - mean_new;
  return ((d.array().square().colwise() / (2 * var_new.array())).colwise().sum().transpose().array() +
          constant.sum());
}

template <class Scalar>
void gaussian_sample(const Mat<Scalar>& mean, const Vec<Scalar>& log_std, std::mt19937_64& rng, Mat<Scalar>& out) {
  std::normal_distribution<double> normal(0.0, 1.0);
  out.resize(mean.rows(), mean.cols());
  for (Eigen::Index b = 0; b < mean.cols(); ++b) {
    for (Eigen::Index i = 0; i < mean.rows(); ++i) {
      out(i, b) = mean(i, b) + std::exp(log_std[i]) * static_cast<Scalar>(normal(rng));
    }
  }
}

// ---- Dueling Q head (Wang et al., 2016): Q = V + A - mean(A). ----

// `head` is (1 + A) x B: row 0 the value stream, rows 1..A the advantage stream.
template <class Scalar>
void dueling_q(const Mat<Scalar>& head, Mat<Scalar>& q) {
  const Eigen::Index a = head.rows() - 1;
  const RowVec<Scalar> mean = head.bottomRows(a).colwise().mean();
  q = head.bottomRows(a).rowwise() - mean;
  q.rowwise() += head.row(0);
}

// The gradient w.r.t. the head given dL/dQ.
template <class Scalar>
void dueling_q_backward(const Mat<Scalar>& dq, Mat<Scalar>& dhead) {
  const Eigen::Index a = dq.rows();
  dhead.resize(a + 1, dq.cols());
  dhead.row(0) = dq.colwise().sum();
  const RowVec<Scalar> mean = dq.colwise().sum() / Scalar(a);
  dhead.bottomRows(a) = dq.rowwise() - mean;
}

}  // namespace ddsrl::core::nn
