// core/nn: every derivative against finite differences (in double), the Fisher-vector product
// against an explicitly built Fisher matrix, the optimizers against their formulas, and exact
// save/load.
#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "core/nn/distributions.hpp"
#include "core/nn/mlp.hpp"
#include "core/nn/optimizer.hpp"

using namespace ddsrl::core::nn;
using MlpD = Mlp<double>;
using MatD = MlpD::Matrix;
using VecD = MlpD::Vector;

namespace {

MlpD random_net(std::vector<int> sizes, Activation hidden, Activation output, unsigned seed) {
  MlpD net({sizes, hidden, output});
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 0.5);
  for (Eigen::Index i = 0; i < net.num_params(); ++i) net.params()[i] = normal(rng);
  return net;
}

MatD random_matrix(Eigen::Index r, Eigen::Index c, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  MatD m(r, c);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = normal(rng);
  return m;
}

// sum(c .* f(x)) for the network's current parameters.
double weighted_output(const MlpD& net, const MatD& x, const MatD& c) {
  MlpD::Cache cache;
  return (net.forward(x, cache).array() * c.array()).sum();
}

}  // namespace

class MlpGradients : public ::testing::TestWithParam<std::pair<Activation, Activation>> {};

TEST_P(MlpGradients, BackwardMatchesFiniteDifferences) {
  const auto [hidden, output] = GetParam();
  MlpD net = random_net({3, 5, 4, 2}, hidden, output, 1);
  const MatD x = random_matrix(3, 6, 2), c = random_matrix(2, 6, 3);
  MlpD::Cache cache;
  net.forward(x, cache);
  VecD grad = VecD::Zero(net.num_params());
  MatD dx;
  net.backward(cache, c, grad, &dx);
  const double eps = 1e-6;
  for (Eigen::Index i = 0; i < net.num_params(); ++i) {
    const double saved = net.params()[i];
    net.params()[i] = saved + eps;
    const double up = weighted_output(net, x, c);
    net.params()[i] = saved - eps;
    const double down = weighted_output(net, x, c);
    net.params()[i] = saved;
    EXPECT_NEAR(grad[i], (up - down) / (2 * eps), 1e-6) << "param " << i;
  }
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    MatD xp = x, xm = x;
    xp.data()[i] += eps;
    xm.data()[i] -= eps;
    EXPECT_NEAR(dx.data()[i], (weighted_output(net, xp, c) - weighted_output(net, xm, c)) / (2 * eps), 1e-6);
  }
}

TEST_P(MlpGradients, BackwardInputEqualsBackwardsInputGradient) {
  const auto [hidden, output] = GetParam();
  MlpD net = random_net({3, 5, 4, 2}, hidden, output, 7);
  const MatD x = random_matrix(3, 6, 8), c = random_matrix(2, 6, 9);
  MlpD::Cache cache;
  net.forward(x, cache);
  VecD grad = VecD::Zero(net.num_params());
  MatD dx, dx_only;
  net.backward(cache, c, grad, &dx);
  net.backward_input(cache, c, dx_only);
  EXPECT_LT((dx - dx_only).cwiseAbs().maxCoeff(), 1e-14);
}

TEST_P(MlpGradients, JacobianVectorProductMatchesFiniteDifferences) {
  const auto [hidden, output] = GetParam();
  MlpD net = random_net({3, 5, 4, 2}, hidden, output, 4);
  const MatD x = random_matrix(3, 6, 5);
  const VecD v = random_matrix(net.num_params(), 1, 6);
  MlpD::Cache cache;
  net.forward(x, cache);
  MatD jv;
  net.jvp(cache, v, jv);
  const double eps = 1e-6;
  const VecD saved = net.params();
  MlpD::Cache c2;
  net.params() = saved + eps * v;
  const MatD up = net.forward(x, c2);
  net.params() = saved - eps * v;
  const MatD down = net.forward(x, c2);
  EXPECT_LT(((up - down) / (2 * eps) - jv).cwiseAbs().maxCoeff(), 1e-6);
}

INSTANTIATE_TEST_SUITE_P(Activations, MlpGradients,
                         ::testing::Values(std::pair(Activation::kTanh, Activation::kIdentity),
                                           std::pair(Activation::kRelu, Activation::kIdentity),
                                           std::pair(Activation::kTanh, Activation::kTanh)));

TEST(Fisher, VectorProductEqualsTheExplicitFisherMatrix) {
  // A tiny categorical policy: F = (1/B) sum_b J_b^T M_b J_b with M_b the logits' Fisher.
  MlpD net = random_net({2, 3, 3}, Activation::kTanh, Activation::kIdentity, 7);
  const MatD x = random_matrix(2, 4, 8);
  MlpD::Cache cache;
  const MatD logits = net.forward(x, cache);
  MatD logp;
  log_softmax(logits, logp);
  const Eigen::Index n = net.num_params();

  // Explicit: columns of J from unit directions.
  std::vector<MatD> jcols(n);
  for (Eigen::Index i = 0; i < n; ++i) net.jvp(cache, VecD::Unit(n, i), jcols[i]);
  MatD fisher = MatD::Zero(n, n);
  for (Eigen::Index b = 0; b < x.cols(); ++b) {
    MatD jb(3, n);
    for (Eigen::Index i = 0; i < n; ++i) jb.col(i) = jcols[i].col(b);
    const VecD p = logp.col(b).array().exp();
    const MatD m = MatD(p.asDiagonal()) - p * p.transpose();
    fisher += jb.transpose() * m * jb / double(x.cols());
  }
  // Matrix-free: J v, then M, then J^T by backward.
  const VecD v = random_matrix(n, 1, 9);
  MatD jv, mjv;
  net.jvp(cache, v, jv);
  categorical_fisher_apply(logp, jv, mjv);
  VecD fv = VecD::Zero(n);
  net.backward(cache, mjv / double(x.cols()), fv);
  EXPECT_LT((fv - fisher * v).cwiseAbs().maxCoeff(), 1e-10);

  // And the Fisher is the Hessian of the mean KL at the current parameters.
  const double eps = 1e-4;
  auto mean_kl = [&](const VecD& params) {
    MlpD other = net;
    other.params() = params;
    MlpD::Cache c;
    MatD lp;
    log_softmax(MatD(other.forward(x, c)), lp);
    return categorical_kl(logp, lp).mean();
  };
  // Second directional derivative: v^T F v.
  const double quad = (mean_kl(net.params() + eps * v) - 2 * mean_kl(net.params()) +
                       mean_kl(net.params() - eps * v)) / (eps * eps);
  EXPECT_NEAR(quad, v.dot(fisher * v), 1e-5 * std::max(1.0, std::abs(quad)));
}

TEST(Distributions, CategoricalGradientsMatchFiniteDifferences) {
  const MatD logits = random_matrix(4, 5, 10);
  const std::vector<int> actions = {0, 3, 1, 2, 3};
  const VecD w = random_matrix(5, 1, 11), c = random_matrix(5, 1, 12);
  auto objective = [&](const MatD& z) {
    MatD lp;
    log_softmax(z, lp);
    return (w.array() * categorical_log_prob<double>(lp, actions).array()).sum() +
           (c.array() * categorical_entropy(lp).array()).sum();
  };
  MatD logp, grad;
  log_softmax(logits, logp);
  EXPECT_LT((logp.array().exp().colwise().sum() - 1.0).abs().maxCoeff(), 1e-12);
  categorical_grad<double>(logp, actions, w, c, grad);
  for (Eigen::Index i = 0; i < logits.size(); ++i) {
    MatD up = logits, down = logits;
    up.data()[i] += 1e-6;
    down.data()[i] -= 1e-6;
    EXPECT_NEAR(grad.data()[i], (objective(up) - objective(down)) / 2e-6, 1e-6);
  }
  EXPECT_LT(categorical_kl(logp, logp).cwiseAbs().maxCoeff(), 1e-12);
  MatD other;
  log_softmax(MatD(random_matrix(4, 5, 13)), other);
  EXPECT_GT(categorical_kl(logp, other).minCoeff(), 0.0);
}

TEST(Distributions, GaussianGradientsMatchFiniteDifferences) {
  const MatD mean = random_matrix(2, 6, 14), actions = random_matrix(2, 6, 15);
  const VecD log_std = VecD::Constant(2, -0.3), w = random_matrix(6, 1, 16);
  auto objective = [&](const MatD& m, const VecD& ls) {
    return (w.array() * gaussian_log_prob<double>(m, ls, actions).array()).sum();
  };
  MatD dmean;
  VecD dlog_std;
  gaussian_grad<double>(mean, log_std, actions, w, dmean, dlog_std);
  for (Eigen::Index i = 0; i < mean.size(); ++i) {
    MatD up = mean, down = mean;
    up.data()[i] += 1e-6;
    down.data()[i] -= 1e-6;
    EXPECT_NEAR(dmean.data()[i], (objective(up, log_std) - objective(down, log_std)) / 2e-6, 1e-6);
  }
  for (Eigen::Index i = 0; i < 2; ++i) {
    VecD up = log_std, down = log_std;
    up[i] += 1e-6;
    down[i] -= 1e-6;
    EXPECT_NEAR(dlog_std[i], (objective(mean, up) - objective(mean, down)) / 2e-6, 1e-6);
  }
  // The density integrates to one in 1-D (a sanity check of the constant).
  const VecD ls1 = VecD::Constant(1, 0.2);
  double integral = 0.0;
  for (double a = -10; a <= 10; a += 1e-3) {
    integral += std::exp(gaussian_log_prob<double>(MatD::Zero(1, 1), ls1, MatD::Constant(1, 1, a))[0]) * 1e-3;
  }
  EXPECT_NEAR(integral, 1.0, 1e-6);
  EXPECT_NEAR(gaussian_entropy<double>(ls1), 0.2 + 0.5 * std::log(2 * std::numbers::pi * std::numbers::e), 1e-12);
  EXPECT_NEAR(gaussian_kl<double>(mean, log_std, mean, log_std).cwiseAbs().maxCoeff(), 0.0, 1e-12);
  EXPECT_GT(gaussian_kl<double>(mean, log_std, actions, VecD::Constant(2, 0.1)).minCoeff(), 0.0);
}

// gSDE: log pi and the entropy of the per-state Gaussian, through std = sqrt(exp(2L)^T phi^2 +
// eps), against finite differences in the mean and in every entry of L; the jvp against the
// same differences of log std; the KL against its closed form's properties.
TEST(Distributions, SdeGradientsMatchFiniteDifferences) {
  const int h = 3, a = 2, b = 5;
  const MatD phi = random_matrix(h, b, 20).array().tanh().matrix(), mean = random_matrix(a, b, 21),
             actions = random_matrix(a, b, 22);
  const MatD log_std = 0.3 * random_matrix(h, a, 23);
  const VecD w = random_matrix(b, 1, 24), c = random_matrix(b, 1, 25);
  auto std_of = [&](const MatD& L) {
    MatD s;
    sde_std<double>(phi, L, s);
    return s;
  };
  // sum_b w_b log pi(a_b) + c_b H_b.
  auto objective = [&](const MatD& m, const MatD& L) {
    const MatD s = std_of(L);
    return (w.array() * gaussian_log_prob_std<double>(m, s, actions).array()).sum() +
           (c.array() * gaussian_entropy_std<double>(s).array()).sum();
  };
  const MatD s = std_of(log_std);
  for (int j = 0; j < a; ++j) {
    for (int k = 0; k < b; ++k) {
      const double expected = std::sqrt((phi.col(k).array().square() * (2 * log_std.col(j).array()).exp()).sum() + kSdeEpsilon);
      EXPECT_NEAR(s(j, k), expected, 1e-12);
    }
  }
  MatD dmean, dlog_sigma, dL(h, a);
  gaussian_grad_std<double>(mean, s, actions, w, dmean, dlog_sigma);
  dlog_sigma.array().rowwise() += c.transpose().array();  // dH_b/dlog std_jb = 1
  sde_log_std_backward<double>(phi, log_std, s, dlog_sigma, dL);
  for (Eigen::Index i = 0; i < mean.size(); ++i) {
    MatD up = mean, down = mean;
    up.data()[i] += 1e-6;
    down.data()[i] -= 1e-6;
    EXPECT_NEAR(dmean.data()[i], (objective(up, log_std) - objective(down, log_std)) / 2e-6, 1e-6);
  }
  const MatD v = random_matrix(h, a, 26);
  MatD jv;
  sde_log_std_jvp<double>(phi, log_std, s, v, jv);
  const MatD log_s_up = std_of(log_std + 1e-6 * v).array().log(), log_s_down = std_of(log_std - 1e-6 * v).array().log();
  EXPECT_LT((jv - (log_s_up - log_s_down) / 2e-6).cwiseAbs().maxCoeff(), 1e-6);
  for (Eigen::Index i = 0; i < log_std.size(); ++i) {
    MatD up = log_std, down = log_std;
    up.data()[i] += 1e-6;
    down.data()[i] -= 1e-6;
    EXPECT_NEAR(dL.data()[i], (objective(mean, up) - objective(mean, down)) / 2e-6, 1e-6) << "L entry " << i;
  }
  // One std for every state is the plain Gaussian's special case.
  const MatD same = MatD::Constant(a, b, std::exp(-0.3));
  EXPECT_LT((gaussian_log_prob_std<double>(mean, same, actions) -
             gaussian_log_prob<double>(mean, VecD::Constant(a, -0.3), actions)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(gaussian_kl_std<double>(mean, s, mean, s).cwiseAbs().maxCoeff(), 0.0, 1e-12);
  EXPECT_LT((gaussian_kl_std<double>(mean, same, actions, same) -
             gaussian_kl<double>(mean, VecD::Constant(a, -0.3), actions, VecD::Constant(a, -0.3))).cwiseAbs().maxCoeff(),
            1e-12);
  EXPECT_GT(gaussian_kl_std<double>(mean, s, actions, 2 * s).minCoeff(), 0.0);
}

// The noise E^T phi that sde_act adds has, over many draws of E, the std that sde_std states.
TEST(Distributions, SdeNoiseHasTheStatedStd) {
  const int h = 4, a = 2, draws = 40000;
  const MatD phi = random_matrix(h, 1, 30).array().tanh().matrix(), log_std = 0.4 * random_matrix(h, a, 31);
  MatD s;
  sde_std<double>(phi, log_std, s);
  std::mt19937_64 rng(32);
  Eigen::Array2d sum = Eigen::Array2d::Zero(), sq = Eigen::Array2d::Zero();
  MatD noise, act;
  for (int k = 0; k < draws; ++k) {
    sde_sample_noise<double>(log_std, 1, rng, noise);
    sde_act<double>(MatD::Zero(a, 1), phi, noise, act);
    sum += act.col(0).array();
    sq += act.col(0).array().square();
  }
  for (int j = 0; j < a; ++j) {
    const double mean = sum[j] / draws, var = sq[j] / draws - mean * mean;
    EXPECT_NEAR(mean, 0.0, 4 * s(j, 0) / std::sqrt(draws));
    EXPECT_NEAR(std::sqrt(var), s(j, 0), 0.02 * s(j, 0)) << "action dimension " << j;
  }
}

TEST(Distributions, SquashedGaussianGradientsMatchFiniteDifferences) {
  // Head rows: 2 means, 2 log stds (inside the clamp); a loss of the action and the log-prob.
  MatD head = random_matrix(4, 5, 30);
  head.bottomRows(2) *= 0.5;
  const MatD eps = random_matrix(2, 5, 31), cu = random_matrix(2, 5, 32);
  const VecD cl = random_matrix(5, 1, 33);
  auto objective = [&](const MatD& h) {
    MatD pre, u;
    VecD lp;
    squashed_gaussian_sample<double>(h, eps, pre, u, lp);
    return (cu.array() * u.array()).sum() + (cl.array() * lp.array()).sum();
  };
  MatD pre, u, dhead;
  VecD lp;
  squashed_gaussian_sample<double>(head, eps, pre, u, lp);
  squashed_gaussian_backward<double>(head, eps, u, cu, cl, dhead);
  for (Eigen::Index i = 0; i < head.size(); ++i) {
    MatD up = head, down = head;
    up.data()[i] += 1e-6;
    down.data()[i] -= 1e-6;
    EXPECT_NEAR(dhead.data()[i], (objective(up) - objective(down)) / 2e-6, 1e-6) << "head entry " << i;
  }
  // The log-prob is the Gaussian's minus the squash's log-Jacobian, term by term.
  for (Eigen::Index b = 0; b < 5; ++b) {
    double expected = 0;
    for (Eigen::Index j = 0; j < 2; ++j) {
      const double s = std::exp(head(2 + j, b)), x = head(j, b) + s * eps(j, b);
      EXPECT_NEAR(u(j, b), std::tanh(x), 1e-15);
      expected += -0.5 * eps(j, b) * eps(j, b) - std::log(s) - 0.5 * std::log(2 * std::numbers::pi) -
                  std::log(1 - std::tanh(x) * std::tanh(x));
    }
    EXPECT_NEAR(lp[b], expected, 1e-9);
  }
  // A log std outside the clamp gets no gradient and acts as the bound.
  MatD wide = head;
  wide(2, 0) = 5.0;
  squashed_gaussian_sample<double>(wide, eps, pre, u, lp);
  squashed_gaussian_backward<double>(wide, eps, u, cu, cl, dhead);
  EXPECT_EQ(dhead(2, 0), 0.0);
  EXPECT_NEAR(pre(0, 0), wide(0, 0) + std::exp(kSquashedLogStdMax) * eps(0, 0), 1e-12);
}

TEST(Distributions, SquashLogJacobianIsStable) {
  for (double x : {-3.0, -0.5, 0.0, 0.7, 4.0}) {
    EXPECT_NEAR(log_one_minus_tanh_squared(x), std::log(1 - std::tanh(x) * std::tanh(x)), 1e-9) << x;
  }
  // Where 1 - tanh(x)^2 rounds to 0 the stable form stays finite: -2|x| + 2 log 2 asymptotically.
  EXPECT_NEAR(log_one_minus_tanh_squared(40.0f), -80.0f + 2.0f * std::log(2.0f), 1e-3f);
  EXPECT_NEAR(log_one_minus_tanh_squared(-40.0), -80.0 + 2.0 * std::log(2.0), 1e-9);
}

TEST(Distributions, DuelingHeadGradient) {
  const MatD head = random_matrix(4, 3, 17), c = random_matrix(3, 3, 18);
  MatD q, dhead;
  dueling_q(head, q);
  EXPECT_LT((q.colwise().mean() - head.row(0)).cwiseAbs().maxCoeff(), 1e-12);  // mean(Q) = V
  dueling_q_backward<double>(c, dhead);
  for (Eigen::Index i = 0; i < head.size(); ++i) {
    MatD up = head, down = head, qu, qd;
    up.data()[i] += 1e-6;
    down.data()[i] -= 1e-6;
    dueling_q(up, qu);
    dueling_q(down, qd);
    EXPECT_NEAR(dhead.data()[i], ((qu - qd).array() * c.array()).sum() / 2e-6, 1e-6);
  }
}

TEST(Optimizers, AdamFollowsItsFormula) {
  Vectorf p = Vectorf::Constant(3, 1.0f), g(3);
  g << 0.5f, -1.0f, 2.0f;
  Adam adam(3, {0.1f, 0.9f, 0.999f, 1e-8f});
  adam.step(p, g);
  // After one step m_hat = g and v_hat = g^2: each parameter moves by lr * sign(g).
  EXPECT_NEAR(p[0], 0.9f, 1e-6f);
  EXPECT_NEAR(p[1], 1.1f, 1e-6f);
  EXPECT_NEAR(p[2], 0.9f, 1e-6f);
  // It minimizes a quadratic.
  Vectorf x = Vectorf::Constant(4, 3.0f);
  Adam opt(4, {0.05f});
  for (int i = 0; i < 2000; ++i) opt.step(x, 2.0f * x);
  EXPECT_LT(x.cwiseAbs().maxCoeff(), 1e-2f);
}

TEST(Optimizers, RmsPropAndClipping) {
  Vectorf p = Vectorf::Zero(2), g(2);
  g << 3.0f, -4.0f;
  RmsProp rms(2, {0.01f, 0.99f, 0.0f});
  rms.step(p, g);
  // v = 0.01 g^2, so the step is lr g / (0.1 |g|) = 0.1 sign(g).
  EXPECT_NEAR(p[0], -0.1f, 1e-6f);
  EXPECT_NEAR(p[1], 0.1f, 1e-6f);
  Vectorf c = g;
  EXPECT_FLOAT_EQ(clip_grad_norm(c, 0.5f), 5.0f);
  EXPECT_NEAR(c.norm(), 0.5f, 1e-6f);
  EXPECT_NEAR(c[0] / c[1], -0.75f, 1e-6f);
  Vectorf small = g;
  clip_grad_norm(small, 10.0f);
  EXPECT_EQ(small, g);
}

TEST(MlpInit, OrthogonalWithGains) {
  Mlp<float> net({{4, 64, 64, 2}, Activation::kTanh, Activation::kIdentity});
  std::mt19937_64 rng(3);
  net.init_orthogonal(rng, {std::sqrt(2.0), std::sqrt(2.0), 0.01});
  const Eigen::MatrixXf w0 = net.weight(0);  // 64 x 4: orthonormal columns
  EXPECT_LT((w0.transpose() * w0 - 2.0f * Eigen::MatrixXf::Identity(4, 4)).cwiseAbs().maxCoeff(), 1e-4f);
  const Eigen::MatrixXf w2 = net.weight(2);  // 2 x 64: orthonormal rows
  EXPECT_LT((w2 * w2.transpose() - 1e-4f * Eigen::MatrixXf::Identity(2, 2)).cwiseAbs().maxCoeff(), 1e-7f);
  EXPECT_EQ(net.bias(1).cwiseAbs().maxCoeff(), 0.0f);
}

TEST(MlpFiles, SaveAndLoadAreExact) {
  Mlp<float> net({{4, 16, 3}, Activation::kRelu, Activation::kIdentity});
  std::mt19937_64 rng(4);
  net.init_orthogonal(rng, {1.0, 1.0});
  net.bias(0).setConstant(0.25f);
  ddsrl::core::io::Writer file;
  net.save(file);
  ddsrl::core::io::Reader in(file.bytes());
  const Mlp<float> back = Mlp<float>::load(in);
  EXPECT_TRUE(in.at_end());
  EXPECT_EQ(back.spec(), net.spec());
  const Eigen::MatrixXf x = Eigen::MatrixXf::Random(4, 10);
  Mlp<float>::Cache c1, c2;
  const Eigen::MatrixXf y1 = net.forward(x, c1), y2 = back.forward(x, c2);
  EXPECT_EQ(std::memcmp(y1.data(), y2.data(), sizeof(float) * y1.size()), 0);

  const std::string junk = "not a network";
  ddsrl::core::io::Reader bad({reinterpret_cast<const std::uint8_t*>(junk.data()), junk.size()});
  EXPECT_THROW(Mlp<float>::load(bad), ddsrl::core::io::FormatError);
  // Every prefix fails cleanly.
  for (std::size_t cut = 0; cut < file.size(); ++cut) {
    ddsrl::core::io::Reader half(file.bytes().first(cut));
    EXPECT_THROW(Mlp<float>::load(half), ddsrl::core::io::FormatError) << cut;
  }
  // A double network is not a float one.
  ddsrl::core::io::Writer d;
  MlpD({{2, 2}}).save(d);
  ddsrl::core::io::Reader din(d.bytes());
  EXPECT_THROW(Mlp<float>::load(din), ddsrl::core::io::FormatError);
}

TEST(MlpErrors, BadSizesAndInputs) {
  EXPECT_THROW(Mlp<float>({{4}}), std::invalid_argument);
  EXPECT_THROW(Mlp<float>({{4, 0, 2}}), std::invalid_argument);
  Mlp<float> net({{4, 8, 2}});
  Mlp<float>::Cache c;
  EXPECT_THROW(net.forward(Eigen::MatrixXf::Zero(3, 5), c), std::invalid_argument);
  EXPECT_THROW(activation_from_string("sigmoid"), std::invalid_argument);
}
