// Policy heads over batches (one sample per column): a categorical distribution from logits,
// a diagonal Gaussian with a state-independent log standard deviation or (gSDE) one per state,
// and the tanh-squashed Gaussian of SAC. Each function states what it computes; gradients are with respect to the
// head's inputs (logits, mean, log_std), for the learners to pass back through the network. Templated on the scalar so the
// tests can check them in double. Pure functions: thread-safe.
#pragma once

#include <Eigen/Core>
#include <algorithm>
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

// ---- Diagonal Gaussian with a standard deviation per state; mean and std A x B. ----
// What generalized state-dependent exploration (gSDE) acts with; the functions above are the
// special case of one std for every state.

template <class Scalar>
Vec<Scalar> gaussian_log_prob_std(const Mat<Scalar>& mean, const Mat<Scalar>& sigma, const Mat<Scalar>& actions) {
  const Scalar half_log_2pi = Scalar(0.5 * std::log(2 * std::numbers::pi));
  const auto z = (actions - mean).array() / sigma.array();
  Vec<Scalar> out = (-Scalar(0.5) * z.square().colwise().sum() - sigma.array().log().colwise().sum()).transpose();
  out.array() -= half_log_2pi * Scalar(mean.rows());
  return out;
}

// sum_j (log std_j + 0.5 log(2 pi e)) per column.
template <class Scalar>
Vec<Scalar> gaussian_entropy_std(const Mat<Scalar>& sigma) {
  return (sigma.array().log().colwise().sum().transpose() +
          Scalar(0.5 * std::log(2 * std::numbers::pi * std::numbers::e)) * Scalar(sigma.rows()))
      .matrix();
}

// d/dmean and d/dlog(std) (both A x B) of sum_b w_b log pi(a_b | s_b).
template <class Scalar>
void gaussian_grad_std(const Mat<Scalar>& mean, const Mat<Scalar>& sigma, const Mat<Scalar>& actions, const Vec<Scalar>& w,
                       Mat<Scalar>& dmean, Mat<Scalar>& dlog_std) {
  const Mat<Scalar> z = ((actions - mean).array() / sigma.array()).matrix();
  dmean = (z.array() / sigma.array()).rowwise() * w.transpose().array();
  dlog_std = (z.array().square() - Scalar(1)).rowwise() * w.transpose().array();
}

// KL(old || new) per column.
template <class Scalar>
Vec<Scalar> gaussian_kl_std(const Mat<Scalar>& mean_old, const Mat<Scalar>& std_old, const Mat<Scalar>& mean_new,
                            const Mat<Scalar>& std_new) {
  const auto var_new = std_new.array().square();
  return ((std_new.array() / std_old.array()).log() +
          (std_old.array().square() + (mean_old - mean_new).array().square()) / (2 * var_new) - Scalar(0.5))
      .colwise()
      .sum()
      .transpose();
}

// ---- gSDE (Raffin, Kober and Stulp, 2022): exploration noise linear in the policy's features. ----
// The features phi (H x B) are the policy network's last hidden layer, held constant (SB3's
// learn_features=False); the parameters are a log std matrix L (H x A). A noise matrix
// E ~ N(0, exp(L)^2) is drawn now and then and the action is mean + E^T phi, so the noise
// changes smoothly with the state between draws. Its distribution given the state is the
// diagonal Gaussian of std_j = sqrt(sum_i phi_i^2 exp(2 L_ij) + kSdeEpsilon), which the
// learners train (Stable-Baselines3's StateDependentNoiseDistribution, full_std, epsilon 1e-6).

inline constexpr double kSdeEpsilon = 1e-6;

// std (A x B) from phi (H x B) and L (H x A).
template <class Scalar>
void sde_std(const Mat<Scalar>& phi, const Eigen::Ref<const Mat<Scalar>>& log_std, Mat<Scalar>& sigma) {
  sigma.noalias() = (2 * log_std.array()).exp().matrix().transpose() * phi.array().square().matrix();
  sigma = (sigma.array() + Scalar(kSdeEpsilon)).sqrt();
}

// Chains d/dlog(std) (A x B) back to L: dL_ij = exp(2 L_ij) sum_b phi_ib^2 dlog_std_jb / std_jb^2.
template <class Scalar>
void sde_log_std_backward(const Mat<Scalar>& phi, const Eigen::Ref<const Mat<Scalar>>& log_std, const Mat<Scalar>& sigma,
                          const Mat<Scalar>& dlog_std, Eigen::Ref<Mat<Scalar>> dL) {
  const Mat<Scalar> scaled = (dlog_std.array() / sigma.array().square()).matrix();
  dL.noalias() = phi.array().square().matrix() * scaled.transpose();
  dL.array() *= (2 * log_std.array()).exp();
}

// The forward: the change of log(std) (A x B) along a direction V (H x A) of L.
template <class Scalar>
void sde_log_std_jvp(const Mat<Scalar>& phi, const Eigen::Ref<const Mat<Scalar>>& log_std, const Mat<Scalar>& sigma,
                     const Eigen::Ref<const Mat<Scalar>>& v, Mat<Scalar>& out) {
  out.noalias() = (v.array() * (2 * log_std.array()).exp()).matrix().transpose() * phi.array().square().matrix();
  out.array() /= sigma.array().square();
}

// Draws each column of `noise` (H*A x batch) as an H x A matrix (column-major) of N(0, exp(L)^2).
template <class Scalar>
void sde_sample_noise(const Eigen::Ref<const Mat<Scalar>>& log_std, Eigen::Index batch, std::mt19937_64& rng,
                      Mat<Scalar>& noise) {
  std::normal_distribution<double> normal(0.0, 1.0);
  const Eigen::Index h = log_std.rows();
  noise.resize(log_std.size(), batch);
  for (Eigen::Index b = 0; b < batch; ++b) {
    for (Eigen::Index k = 0; k < log_std.size(); ++k) {
      noise(k, b) = std::exp(log_std(k % h, k / h)) * static_cast<Scalar>(normal(rng));
    }
  }
}

// The actions mean + E_b^T phi_b, E_b column b of `noise` as an H x A matrix.
template <class Scalar>
void sde_act(const Mat<Scalar>& mean, const Mat<Scalar>& phi, const Mat<Scalar>& noise, Mat<Scalar>& out) {
  const Eigen::Index h = phi.rows(), a = mean.rows();
  out = mean;
  for (Eigen::Index b = 0; b < mean.cols(); ++b) {
    const Eigen::Map<const Mat<Scalar>> e(noise.col(b).data(), h, a);
    out.col(b).noalias() += e.transpose() * phi.col(b);
  }
}

// ---- Tanh-squashed diagonal Gaussian (SAC; Haarnoja et al., 2018, appendix C). ----
// `head` is 2A x B: rows 0..A-1 the mean, rows A..2A-1 the log standard deviation, clamped to
// [kSquashedLogStdMin, kSquashedLogStdMax] (Stable-Baselines3's bounds). With standard normal
// noise `eps` (A x B) the action is u = tanh(pre), pre = mean + std * eps (reparameterized: the
// gradient flows through mean and std with eps held fixed), and
//   log pi(u | s) = sum_j [log N(pre_j; mean_j, std_j) - log(1 - u_j^2)],
// the change of variables of the squash, with log(1 - tanh(x)^2) = 2 (log 2 - x - softplus(-2x))
// evaluated stably (no 1e-6 fudge: exact for every x).

inline constexpr double kSquashedLogStdMin = -20.0, kSquashedLogStdMax = 2.0;

// log(1 - tanh(x)^2), stable for large |x|.
template <class Scalar>
Scalar log_one_minus_tanh_squared(Scalar x) {
  const Scalar z = Scalar(-2) * x;
  const Scalar softplus = z > Scalar(0) ? z + std::log1p(std::exp(-z)) : std::log1p(std::exp(z));
  return Scalar(2) * (Scalar(std::numbers::ln2) - x - softplus);
}

// Fills pre and u (A x B) and log_prob (B) for the given noise.
template <class Scalar>
void squashed_gaussian_sample(const Mat<Scalar>& head, const Mat<Scalar>& eps, Mat<Scalar>& pre, Mat<Scalar>& u,
                              Vec<Scalar>& log_prob) {
  const Eigen::Index a = head.rows() / 2, b = head.cols();
  const Scalar half_log_2pi = Scalar(0.5 * std::log(2 * std::numbers::pi));
  pre.resize(a, b);
  u.resize(a, b);
  log_prob.resize(b);
  for (Eigen::Index k = 0; k < b; ++k) {
    Scalar lp = 0;
    for (Eigen::Index j = 0; j < a; ++j) {
      const Scalar log_std = std::clamp(head(a + j, k), Scalar(kSquashedLogStdMin), Scalar(kSquashedLogStdMax));
      pre(j, k) = head(j, k) + std::exp(log_std) * eps(j, k);
      u(j, k) = std::tanh(pre(j, k));
      lp += Scalar(-0.5) * eps(j, k) * eps(j, k) - log_std - half_log_2pi - log_one_minus_tanh_squared(pre(j, k));
    }
    log_prob[k] = lp;
  }
}

// The gradient w.r.t. the head (2A x B) of a loss L(u, log_prob) given dL/du (A x B) and
// dL/dlog_prob (B), for the sample squashed_gaussian_sample() made from `head` and `eps`. A log
// std outside its clamp gets no gradient.
template <class Scalar>
void squashed_gaussian_backward(const Mat<Scalar>& head, const Mat<Scalar>& eps, const Mat<Scalar>& u,
                                const Mat<Scalar>& du, const Vec<Scalar>& dlog_prob, Mat<Scalar>& dhead) {
  const Eigen::Index a = head.rows() / 2, b = head.cols();
  dhead.resize(2 * a, b);
  for (Eigen::Index k = 0; k < b; ++k) {
    for (Eigen::Index j = 0; j < a; ++j) {
      // d u / d pre = 1 - u^2; d log_prob / d pre = -d log(1 - tanh^2) / d pre = 2 u.
      const Scalar dpre = du(j, k) * (Scalar(1) - u(j, k) * u(j, k)) + dlog_prob[k] * Scalar(2) * u(j, k);
      dhead(j, k) = dpre;
      const Scalar raw = head(a + j, k);
      const bool inside = raw > Scalar(kSquashedLogStdMin) && raw < Scalar(kSquashedLogStdMax);
      // pre = mean + exp(log_std) eps, and log_prob has -log_std.
      dhead(a + j, k) = inside ? dpre * std::exp(raw) * eps(j, k) - dlog_prob[k] : Scalar(0);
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
