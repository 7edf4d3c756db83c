// SAC and TD3: every gradient of their losses against finite differences in double, their
// critic targets (SAC's soft twin minimum, TD3's smoothed twin minimum) against a brute-force
// computation sample by sample, the temperature loss and its direction, TD3's delayed actor and
// target updates, Polyak targets, a one-step continuous bandit each learns, and hostile config
// values. Above 350 lines on purpose: the two learners share their critics and fixtures, which
// split files would repeat.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/config.hpp"
#include "core/nn/distributions.hpp"
#include "learner/algorithm.hpp"
#include "learner/sac.hpp"
#include "learner/td3.hpp"
#include "learner/twin_critic.hpp"

using namespace ddsrl;
using NetD = core::nn::Mlp<double>;
using MatD = NetD::Matrix;
using VecD = NetD::Vector;
using core::nn::Activation;

namespace {

MatD random_matrix(Eigen::Index r, Eigen::Index c, unsigned seed, double scale = 1.0) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, scale);
  MatD m(r, c);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = normal(rng);
  return m;
}

MatD unit_actions(Eigen::Index a, Eigen::Index b, unsigned seed) {
  return random_matrix(a, b, seed).array().tanh();
}

NetD random_net(std::vector<int> sizes, Activation output, unsigned seed) {
  NetD net({std::move(sizes), Activation::kTanh, output});
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 0.5);
  for (Eigen::Index i = 0; i < net.num_params(); ++i) net.params()[i] = normal(rng);
  return net;
}

// Critics (tanh: smooth, for finite differences) whose targets differ from them.
learner::TwinCritic<double> critics(unsigned seed) {
  std::mt19937_64 rng(seed);
  learner::TwinCritic<double> c(3, 2, {6, 5}, Activation::kTanh, rng);
  for (int i = 0; i < 2; ++i) c.target(i).params() += random_matrix(c.target(i).num_params(), 1, seed + 10 + i, 0.3);
  return c;
}

double q_of(const NetD& net, const MatD& obs, const MatD& u, Eigen::Index b) {
  MatD x(obs.rows() + u.rows(), 1);
  x << obs.col(b), u.col(b);
  NetD::Cache cache;
  return net.forward(x, cache)(0, 0);
}

// Central differences of f over every entry of `v`, against `grad`.
template <class F>
void expect_gradient(VecD& v, const VecD& grad, F f, double tolerance, const char* what) {
  ASSERT_EQ(v.size(), grad.size());
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    const double saved = v[i];
    v[i] = saved + 1e-6;
    const double up = f();
    v[i] = saved - 1e-6;
    const double down = f();
    v[i] = saved;
    EXPECT_NEAR(grad[i], (up - down) / 2e-6, tolerance) << what << " " << i;
  }
}

}  // namespace

// ---- Twin critics. ----

TEST(TwinCritic, RegressionLossAndGradientsMatchABruteForceAndFiniteDifferences) {
  learner::TwinCritic<double> c = critics(1);
  const MatD obs = random_matrix(3, 5, 2), u = unit_actions(2, 5, 3);
  const VecD y = random_matrix(5, 1, 4), w = random_matrix(5, 1, 5).array().abs() + 0.1;
  VecD g0 = VecD::Zero(c.q(0).num_params()), g1 = VecD::Zero(c.q(1).num_params()), abs_td;
  const double loss = c.regress(obs, u, y, w, 0.7, g0, g1, &abs_td);
  double expected = 0;
  for (Eigen::Index b = 0; b < 5; ++b) {
    const double e0 = q_of(c.q(0), obs, u, b) - y[b], e1 = q_of(c.q(1), obs, u, b) - y[b];
    expected += 0.7 * w[b] * (e0 * e0 + e1 * e1) / 5;
    EXPECT_NEAR(abs_td[b], std::max(std::abs(e0), std::abs(e1)), 1e-12);
  }
  EXPECT_NEAR(loss, expected, 1e-12);
  auto f = [&] {
    VecD s0 = VecD::Zero(g0.size()), s1 = VecD::Zero(g1.size());
    return c.regress(obs, u, y, w, 0.7, s0, s1);
  };
  expect_gradient(c.q(0).params(), g0, f, 1e-7, "critic 0 param");
  expect_gradient(c.q(1).params(), g1, f, 1e-7, "critic 1 param");
}

TEST(TwinCritic, ActionGradientGoesThroughTheSmallerCritic) {
  learner::TwinCritic<double> c = critics(6);
  const MatD obs = random_matrix(3, 6, 7);
  MatD u = unit_actions(2, 6, 8);
  const VecD weights = random_matrix(6, 1, 9);
  for (bool twin : {true, false}) {
    VecD q;
    MatD du;
    c.value_and_action_grad(obs, u, weights, twin, q, du);
    auto objective = [&] {
      double total = 0;
      for (Eigen::Index b = 0; b < 6; ++b) {
        const double q0 = q_of(c.q(0), obs, u, b), q1 = q_of(c.q(1), obs, u, b);
        total += weights[b] * (twin ? std::min(q0, q1) : q0);
      }
      return total;
    };
    for (Eigen::Index b = 0; b < 6; ++b) {
      const double q0 = q_of(c.q(0), obs, u, b), q1 = q_of(c.q(1), obs, u, b);
      EXPECT_NEAR(q[b], twin ? std::min(q0, q1) : q0, 1e-12);
    }
    for (Eigen::Index i = 0; i < u.size(); ++i) {
      const double saved = u.data()[i];
      u.data()[i] = saved + 1e-6;
      const double up = objective();
      u.data()[i] = saved - 1e-6;
      const double down = objective();
      u.data()[i] = saved;
      EXPECT_NEAR(du.data()[i], (up - down) / 2e-6, 1e-7) << (twin ? "twin " : "q1 ") << i;
    }
  }
}

TEST(TwinCritic, PolyakMovesEachTargetByTau) {
  learner::TwinCritic<double> c = critics(10);
  const VecD t0 = c.target(0).params(), q0 = c.q(0).params();
  c.polyak(0.25);
  EXPECT_LT((c.target(0).params() - (0.25 * q0 + 0.75 * t0)).cwiseAbs().maxCoeff(), 1e-14);
  c.polyak(1.0);
  EXPECT_EQ(c.target(1).params(), c.q(1).params());
}

// ---- SAC's losses. ----

TEST(SacLosses, TargetIsTheSoftClippedDoubleQOfAFreshSample) {
  learner::TwinCritic<double> c = critics(11);
  NetD actor = random_net({3, 8, 4}, Activation::kIdentity, 12);
  const MatD next_obs = random_matrix(3, 6, 13), eps = random_matrix(2, 6, 14);
  const VecD reward = random_matrix(6, 1, 15);
  VecD discount = VecD::Constant(6, 0.97);
  discount[2] = 0.0;  // a terminated step: the reward alone
  const double alpha = 0.3;
  learner::SacLosses<double> losses;
  VecD y;
  losses.target(actor, c, next_obs, eps, alpha, reward, discount, y);
  for (Eigen::Index b = 0; b < 6; ++b) {
    NetD::Cache cache;
    const MatD head = actor.forward(next_obs.col(b), cache);
    MatD u(2, 1);
    double log_prob = 0;
    for (int j = 0; j < 2; ++j) {
      const double log_std = std::clamp(head(2 + j, 0), -20.0, 2.0);
      const double pre = head(j, 0) + std::exp(log_std) * eps(j, b);
      u(j, 0) = std::tanh(pre);
      log_prob += -0.5 * eps(j, b) * eps(j, b) - log_std - 0.5 * std::log(2 * std::numbers::pi) -
                  std::log(1 - u(j, 0) * u(j, 0));
    }
    const MatD s = next_obs.col(b);
    const double q = std::min(q_of(c.target(0), s, u, 0), q_of(c.target(1), s, u, 0));
    EXPECT_NEAR(y[b], reward[b] + discount[b] * (q - alpha * log_prob), 1e-9) << b;
  }
  EXPECT_EQ(y[2], reward[2]);
}

TEST(SacLosses, ActorGradientMatchesFiniteDifferences) {
  learner::TwinCritic<double> c = critics(16);
  NetD actor = random_net({3, 8, 4}, Activation::kIdentity, 17);
  const MatD obs = random_matrix(3, 5, 18), eps = random_matrix(2, 5, 19);
  learner::SacLosses<double> losses;
  VecD grad = VecD::Zero(actor.num_params()), log_prob;
  const double loss = losses.actor_loss(actor, c, obs, eps, 0.2, grad, log_prob);
  // The loss is alpha log pi - min Q, averaged, at the sample's log-probabilities.
  NetD::Cache cache;
  MatD pre, u;
  VecD expected_lp;
  core::nn::squashed_gaussian_sample<double>(actor.forward(obs, cache), eps, pre, u, expected_lp);
  double expected = 0;
  for (Eigen::Index b = 0; b < 5; ++b) {
    expected += (0.2 * expected_lp[b] - std::min(q_of(c.q(0), obs, u, b), q_of(c.q(1), obs, u, b))) / 5;
  }
  EXPECT_NEAR(loss, expected, 1e-12);
  EXPECT_LT((log_prob - expected_lp).cwiseAbs().maxCoeff(), 1e-12);
  expect_gradient(actor.params(), grad, [&] {
    VecD g = VecD::Zero(actor.num_params()), lp;
    return losses.actor_loss(actor, c, obs, eps, 0.2, g, lp);
  }, 1e-7, "actor param");
  // The critics are not what the actor's loss trains: their parameters are untouched.
  EXPECT_EQ(c.q(0).params(), critics(16).q(0).params());
}

TEST(SacLosses, TemperatureLossAndItsGradient) {
  const VecD log_prob = random_matrix(7, 1, 20);
  double grad = 0;
  const double log_alpha = -0.4, target = -2.0;
  const double loss = learner::SacLosses<double>::temperature_loss(log_alpha, log_prob, target, grad);
  EXPECT_NEAR(loss, -log_alpha * (log_prob.array() + target).mean(), 1e-14);
  double g_up = 0, g_down = 0;
  const double up = learner::SacLosses<double>::temperature_loss(log_alpha + 1e-6, log_prob, target, g_up);
  const double down = learner::SacLosses<double>::temperature_loss(log_alpha - 1e-6, log_prob, target, g_down);
  EXPECT_NEAR(grad, (up - down) / 2e-6, 1e-8);
  // Entropy (-mean log pi) below the target: a negative gradient, so descent raises alpha;
  // above it, a positive one.
  learner::SacLosses<double>::temperature_loss(log_alpha, VecD::Constant(4, 3.0), target, grad);  // entropy -3
  EXPECT_LT(grad, 0.0);
  learner::SacLosses<double>::temperature_loss(log_alpha, VecD::Constant(4, -5.0), target, grad);  // entropy 5
  EXPECT_GT(grad, 0.0);
}

// ---- TD3's losses. ----

TEST(Td3Losses, TargetSmoothingClipsTheNoiseThenTheAction) {
  learner::TwinCritic<double> c = critics(21);
  NetD target_actor = random_net({3, 8, 2}, Activation::kTanh, 22);
  const MatD next_obs = random_matrix(3, 8, 23), noise = random_matrix(2, 8, 24, 1.5);  // often beyond the clip
  const VecD reward = random_matrix(8, 1, 25), discount = VecD::Constant(8, 0.9);
  learner::Td3Losses<double> losses;
  VecD y;
  losses.target(target_actor, c, next_obs, noise, 0.5, reward, discount, y);
  int noise_clipped = 0, action_clipped = 0;
  for (Eigen::Index b = 0; b < 8; ++b) {
    NetD::Cache cache;
    const MatD mu = target_actor.forward(next_obs.col(b), cache);
    MatD u(2, 1);
    for (int j = 0; j < 2; ++j) {
      const double n = std::clamp(noise(j, b), -0.5, 0.5);
      noise_clipped += n != noise(j, b);
      u(j, 0) = std::clamp(mu(j, 0) + n, -1.0, 1.0);
      action_clipped += u(j, 0) != mu(j, 0) + n;
      EXPECT_EQ(losses.smoothed()(j, b), u(j, 0));
    }
    const MatD s = next_obs.col(b);
    const double q = std::min(q_of(c.target(0), s, u, 0), q_of(c.target(1), s, u, 0));
    EXPECT_NEAR(y[b], reward[b] + 0.9 * q, 1e-12);
  }
  EXPECT_GT(noise_clipped, 0);  // the case exercised both clips
  EXPECT_GT(action_clipped, 0);
}

TEST(Td3Losses, ActorGradientMatchesFiniteDifferences) {
  learner::TwinCritic<double> c = critics(26);
  NetD actor = random_net({3, 8, 2}, Activation::kTanh, 27);
  const MatD obs = random_matrix(3, 5, 28);
  learner::Td3Losses<double> losses;
  VecD grad = VecD::Zero(actor.num_params());
  const double loss = losses.actor_loss(actor, c, obs, grad);
  NetD::Cache cache;
  const MatD mu = actor.forward(obs, cache);
  double expected = 0;
  for (Eigen::Index b = 0; b < 5; ++b) expected -= q_of(c.q(0), obs, mu, b) / 5;  // Q_1 alone
  EXPECT_NEAR(loss, expected, 1e-12);
  expect_gradient(actor.params(), grad, [&] {
    VecD g = VecD::Zero(actor.num_params());
    return losses.actor_loss(actor, c, obs, g);
  }, 1e-7, "actor param");
}

// ---- The float learners. ----

namespace {

core::SquashedPolicy bandit_policy(bool stochastic, unsigned seed) {
  core::SquashedPolicySpec s;
  s.obs_dim = 1;
  s.action_dim = 1;
  s.stochastic = stochastic;
  s.hidden = {32, 32};
  s.action_low = {-2.0f};
  s.action_high = {2.0f};
  return core::SquashedPolicy(s, seed);
}

// One-step episodes from a constant observation: reward -(a - 0.6)^2 for an action a on the
// box [-2, 2] (0.3 in unit actions), uniformly random actions as a warm-up would give.
core::TransitionBatch bandit_batch(int b, std::mt19937_64& rng) {
  std::uniform_real_distribution<float> uniform(-2.0f, 2.0f);
  core::TransitionBatch batch;
  batch.obs = Eigen::MatrixXf::Ones(1, b);
  batch.next_obs = Eigen::MatrixXf::Ones(1, b);
  batch.action.resize(1, b);
  batch.reward.resize(b);
  batch.discount = Eigen::VectorXf::Zero(b);
  for (int j = 0; j < b; ++j) {
    batch.action(0, j) = uniform(rng);
    batch.reward[j] = -(batch.action(0, j) - 0.6f) * (batch.action(0, j) - 0.6f);
    batch.keys.push_back(static_cast<core::Key>(j));
    batch.probabilities.push_back(1.0 / 1000);
  }
  batch.table_size = 1000;
  return batch;
}

float deterministic_action(core::SquashedPolicy& p) {
  std::vector<int> d;
  Eigen::MatrixXf a;
  p.act_deterministic(Eigen::MatrixXf::Ones(1, 1), d, a);
  return a(0, 0);
}

}  // namespace

TEST(Sac, TemperatureMovesTowardsTheTargetEntropy) {
  for (float target : {50.0f, -50.0f}) {  // far above / below any entropy the policy has
    core::SquashedPolicy p = bandit_policy(true, 1);
    learner::SacConfig c;
    c.set_target_entropy = true;
    c.target_entropy = target;
    c.learning_rate = 1e-3f;
    learner::Sac sac(p, c, 2);
    EXPECT_FLOAT_EQ(sac.log_alpha(), 0.0f);  // "auto" starts at alpha = 1
    std::mt19937_64 rng(3);
    std::vector<double> priorities;
    sac.update(bandit_batch(32, rng), 0.0f, priorities);
    // Adam's first step is the learning rate times the gradient's sign.
    EXPECT_NEAR(sac.log_alpha(), target > 0 ? 1e-3f : -1e-3f, 1e-5f);
    EXPECT_EQ(priorities.size(), 32u);
  }
  core::SquashedPolicy p = bandit_policy(true, 1);
  EXPECT_EQ(learner::Sac(p, {}, 1).target_entropy(), -1.0f);  // SB3's "auto": -|A|
}

TEST(Sac, TargetsFollowByPolyakAveraging) {
  core::SquashedPolicy p = bandit_policy(true, 4);
  learner::SacConfig c;
  c.tau = 0.1f;
  learner::Sac sac(p, c, 5);
  const Eigen::VectorXf before = sac.critics().target(0).params();
  std::mt19937_64 rng(6);
  std::vector<double> priorities;
  sac.update(bandit_batch(16, rng), 0.0f, priorities);
  const Eigen::VectorXf expected = 0.1f * sac.critics().q(0).params() + 0.9f * before;
  EXPECT_LT((sac.critics().target(0).params() - expected).cwiseAbs().maxCoeff(), 1e-6f);
  EXPECT_GT((sac.critics().target(0).params() - before).cwiseAbs().maxCoeff(), 0.0f);
}

TEST(Sac, LearnsAContinuousBandit) {
  core::SquashedPolicy p = bandit_policy(true, 7);
  learner::SacConfig c;
  c.learning_rate = 3e-3f;
  learner::Sac sac(p, c, 8);
  std::mt19937_64 rng(9);
  std::vector<double> priorities;
  for (int i = 0; i < 1500; ++i) sac.update(bandit_batch(64, rng), 0.5f, priorities);
  EXPECT_NEAR(deterministic_action(p), 0.6f, 0.15f);
  EXPECT_LT(std::exp(sac.log_alpha()), 0.5f);  // the temperature fell as the policy sharpened
}

TEST(Td3, DelaysTheActorAndEveryTarget) {
  core::SquashedPolicy p = bandit_policy(false, 10);
  learner::Td3Config c;
  c.policy_delay = 3;
  c.tau = 0.2f;
  learner::Td3 td3(p, c, 11);
  std::mt19937_64 rng(12);
  std::vector<double> priorities;
  const Eigen::VectorXf actor0 = p.net().params(), target_actor0 = td3.target_actor().params();
  const Eigen::VectorXf critic_target0 = td3.critics().target(1).params();
  EXPECT_EQ(actor0, target_actor0);
  for (int step = 1; step <= 2; ++step) {
    const Eigen::VectorXf critic_before = td3.critics().q(1).params();
    const learner::Td3Stats s = td3.update(bandit_batch(16, rng), 0.0f, priorities);
    EXPECT_EQ(s.actor_updates, 0);
    EXPECT_EQ(p.net().params(), actor0) << "the actor moved at step " << step;
    EXPECT_EQ(td3.target_actor().params(), target_actor0);
    EXPECT_EQ(td3.critics().target(1).params(), critic_target0);
    EXPECT_NE(td3.critics().q(1).params(), critic_before) << "the critics learn every step";
  }
  const learner::Td3Stats s = td3.update(bandit_batch(16, rng), 0.0f, priorities);
  EXPECT_EQ(s.updates, 3);
  EXPECT_EQ(s.actor_updates, 1);
  EXPECT_NE(p.net().params(), actor0);
  const Eigen::VectorXf actor_target = 0.2f * p.net().params() + 0.8f * target_actor0;
  EXPECT_LT((td3.target_actor().params() - actor_target).cwiseAbs().maxCoeff(), 1e-6f);
  const Eigen::VectorXf critic_target = 0.2f * td3.critics().q(1).params() + 0.8f * critic_target0;
  EXPECT_LT((td3.critics().target(1).params() - critic_target).cwiseAbs().maxCoeff(), 1e-6f);
}

TEST(Td3, LearnsAContinuousBandit) {
  core::SquashedPolicy p = bandit_policy(false, 13);
  learner::Td3Config c;
  c.learning_rate = 3e-3f;
  learner::Td3 td3(p, c, 14);
  std::mt19937_64 rng(15);
  std::vector<double> priorities;
  for (int i = 0; i < 1500; ++i) td3.update(bandit_batch(64, rng), 0.5f, priorities);
  EXPECT_NEAR(deterministic_action(p), 0.6f, 0.1f);
}

// action_bias: false holds the mean's and the hidden layers' biases at exactly zero (set at the
// learner's construction, never moved), so a zero input acts at the box's centre; SAC's log std
// keeps its bias, and the default moves every bias.
TEST(SacTd3, WithoutActionBiasAZeroInputActsAtTheCentre) {
  for (const bool stochastic : {true, false}) {
    for (const bool action_bias : {true, false}) {
      SCOPED_TRACE(std::string(stochastic ? "sac" : "td3") + (action_bias ? ", with bias" : ", without"));
      core::SquashedPolicy p = bandit_policy(stochastic, 21);
      core::nn::Mlp<float>& net = p.net();
      for (int l = 0; l < net.layers(); ++l) net.bias(l).setConstant(0.25f);  // as a restored policy's
      std::unique_ptr<learner::TransitionLearner> method;
      learner::Td3* td3 = nullptr;
      if (stochastic) {
        learner::SacConfig c;
        c.learning_rate = 3e-3f;
        c.action_bias = action_bias;
        method = std::make_unique<learner::Sac>(p, c, 22);
      } else {
        learner::Td3Config c;
        c.learning_rate = 3e-3f;
        c.policy_delay = 1;
        c.action_bias = action_bias;
        auto made = std::make_unique<learner::Td3>(p, c, 22);
        td3 = made.get();
        method = std::move(made);
      }
      const Eigen::VectorXf before = net.params();
      std::mt19937_64 rng(23);
      std::vector<double> priorities;
      core::Metrics metrics;
      for (int i = 0; i < 300; ++i) method->learn(bandit_batch(64, rng), 0.5f, priorities, metrics);
      const int head = net.layers() - 1;
      for (int l = 0; l < head; ++l) {
        if (action_bias) {
          EXPECT_NE(net.bias(l), before.segment(net.bias_offset(l), net.bias(l).size())) << "layer " << l;
        } else {
          EXPECT_TRUE(net.bias(l).isZero(0.0f)) << "layer " << l << ": " << net.bias(l).transpose();
        }
      }
      EXPECT_EQ(net.bias(head)[0] == 0.0f, !action_bias) << net.bias(head)[0];
      if (td3 != nullptr && !action_bias) {  // the target actor, which the critics' targets act with
        const core::nn::Mlp<float>& target = td3->target_actor();
        for (int l = 0; l < target.layers(); ++l) {
          EXPECT_TRUE(target.bias(l).isZero(0.0f)) << "target layer " << l << ": " << target.bias(l).transpose();
        }
      }
      if (stochastic) {
        EXPECT_NE(net.bias(head)[1], 0.25f) << "the log std keeps a bias that learns";
      }
      std::vector<int> d;
      Eigen::MatrixXf a;
      p.act_deterministic(Eigen::MatrixXf::Zero(1, 1), d, a);
      if (!action_bias) {
        EXPECT_EQ(a(0, 0), 0.0f) << "a zero observation acts at the centre of [-2, 2]";
      }
      // The bandit's best action is still learned from its (constant, non-zero) observation.
      EXPECT_NEAR(deterministic_action(p), 0.6f, 0.3f);
    }
  }
}

TEST(SacTd3, RefuseTheWrongPolicy) {
  core::SquashedPolicy deterministic = bandit_policy(false, 1), stochastic = bandit_policy(true, 1);
  EXPECT_THROW(learner::Sac(deterministic, {}, 1), std::invalid_argument);
  EXPECT_THROW(learner::Td3(stochastic, {}, 1), std::invalid_argument);
}

// ---- Their config sections. ----

namespace {

std::unique_ptr<learner::Algorithm> configure(const std::string& name, const std::string& yaml) {
  core::ConfigNode root = core::ConfigNode::load_string(yaml, "test.yaml");
  std::unique_ptr<learner::Algorithm> a = learner::find_algorithm(name).configure(root.child(name));
  root.expect_all_used();
  return a;
}

}  // namespace

TEST(SacTd3Config, ReadsTheEntropyTemperatureAndRefusesNonsense) {
  EXPECT_NO_THROW(configure("sac", "sac: {ent_coef: auto}"));
  EXPECT_NO_THROW(configure("sac", "sac: {ent_coef: auto_0.1}"));
  EXPECT_NO_THROW(configure("sac", "sac: {ent_coef: 0.05}"));
  for (const char* bad : {"auto_", "auto_x", "autox", "abc", "-1", "0", "0.1x", "nan", "inf", "[1, 2]"}) {
    EXPECT_THROW(configure("sac", std::string("sac: {ent_coef: ") + bad + "}"), core::ConfigError) << bad;
  }
  EXPECT_THROW(configure("sac", "sac: {learning_starts: 2000, buffer_size: 1000}"), core::ConfigError);
  EXPECT_THROW(configure("td3", "td3: {noise_type: pink}"), core::ConfigError);
  EXPECT_THROW(configure("td3", "td3: {policy_delay: 0}"), core::ConfigError);
  EXPECT_THROW(configure("td3", "td3: {tau: 1.5}"), core::ConfigError);
  EXPECT_THROW(configure("td3", "td3: {reward_scale: 0}"), core::ConfigError);
  EXPECT_THROW(configure("sac", "sac: {reward_scale: -1}"), core::ConfigError);
  EXPECT_THROW(configure("sac", "sac: {reward_scale: .nan}"), core::ConfigError);
  EXPECT_THROW(configure("sac", "sac: {critic_hidden: [64, -1]}"), core::ConfigError);
  EXPECT_THROW(configure("sac", "sac: {unknown_key: 1}"), core::ConfigError);
  EXPECT_NO_THROW(configure("sac", "sac: {action_bias: false}"));
  EXPECT_NO_THROW(configure("td3", "td3: {action_bias: true}"));
  for (const char* bad : {"2", "maybe", "[]", "''"}) {
    EXPECT_THROW(configure("sac", std::string("sac: {action_bias: ") + bad + "}"), core::ConfigError) << bad;
    EXPECT_THROW(configure("td3", std::string("td3: {action_bias: ") + bad + "}"), core::ConfigError) << bad;
  }
}

TEST(SacTd3Config, DeclareTheirReplayAndExploration) {
  const auto sac = configure("sac", "sac: {batch_size: 128, learning_starts: 500, n_step: 3}");
  EXPECT_EQ(sac->experience(), core::ExperienceKind::kTransitions);
  EXPECT_EQ(sac->replay().samples_per_insert, 128);  // one gradient step per env step
  EXPECT_EQ(sac->replay().n_step, 3);
  learner::Problem p;
  p.network.obs_dim = 3;
  p.network.action_dim = 1;
  p.network.discrete = false;
  p.action_low = {-2.0f};
  p.action_high = {2.0f};
  EXPECT_EQ(sac->acting(p).behaviour, "squashed_gaussian");
  EXPECT_EQ(sac->acting(p).warmup_steps, 500);
  const auto td3 = configure("td3", "td3: {noise_type: ornstein_uhlenbeck, noise_std: 0.5, samples_per_insert: 64}");
  EXPECT_EQ(td3->acting(p).behaviour, "gaussian_noise");
  EXPECT_EQ(td3->acting(p).noise_type, "ornstein_uhlenbeck");
  EXPECT_FLOAT_EQ(td3->acting(p).noise_std, 0.5f);
  EXPECT_EQ(td3->replay().samples_per_insert, 64);
  EXPECT_EQ(sac->unsuitable(p), "");
  p.network.discrete = true;
  EXPECT_NE(sac->unsuitable(p), "");
  EXPECT_NE(td3->unsuitable(p), "");
  EXPECT_THROW(sac->make_model(p, 1), std::invalid_argument);
  p.network.discrete = false;
  std::unique_ptr<core::Model> model = td3->make_model(p, 1);
  EXPECT_EQ(model->layout().kind, "squashed");
  EXPECT_NO_THROW(td3->make_transition_learner(*model, p, 1));
  EXPECT_THROW(sac->make_transition_learner(*model, p, 1), std::invalid_argument);  // a deterministic policy
}
