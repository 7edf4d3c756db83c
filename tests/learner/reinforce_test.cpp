// REINFORCE with a learned baseline: the policy gradient of one update (read back exactly from
// the first Adam moment, m = (1 - beta1) g after one step) against central finite differences
// in double of -mean((G_t - V(s_t)) log pi(a_t | s_t)) - ent_coef H, with G_t and log pi
// computed here sample by sample (discrete and Gaussian policies, advantages raw and
// normalized); the parameters moved against it; the baseline regressed toward the Monte-Carlo
// returns; each env's steps after its last episode end left out; hostile config values refused.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <numbers>
#include <optional>
#include <random>

#include "core/config.hpp"
#include "core/io/reader.hpp"
#include "core/io/writer.hpp"
#include "core/policy.hpp"
#include "learner/algorithm.hpp"
#include "learner/reinforce.hpp"

using namespace ddsrl;
using NetD = core::nn::Mlp<double>;
using MatD = NetD::Matrix;
using VecD = NetD::Vector;

namespace {

constexpr int kObs = 3, kSteps = 12, kEnvs = 3;

core::PolicySpec spec(bool discrete) {
  core::PolicySpec s;
  s.obs_dim = kObs;
  s.discrete = discrete;
  s.action_dim = discrete ? 3 : 2;
  s.hidden = {8, 8};
  s.init_log_std = -0.3f;
  return s;
}

// Random observations, actions, rewards and old values; env 0 terminates at step 3 and is
// truncated at step 8, env 1 terminates at step 10, env 2 never ends (no complete step).
core::Rollout rollout(const core::PolicySpec& s, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  std::uniform_int_distribution<int> choice(0, s.action_dim - 1);
  core::Rollout r;
  r.steps = kSteps;
  r.envs = kEnvs;
  const int n = kSteps * kEnvs;
  r.obs.resize(kObs, n);
  for (int j = 0; j < r.obs.size(); ++j) r.obs.data()[j] = normal(rng);
  if (s.discrete) {
    for (int j = 0; j < n; ++j) r.discrete_actions.push_back(choice(rng));
  } else {
    r.continuous_actions.resize(s.action_dim, n);
    for (int j = 0; j < r.continuous_actions.size(); ++j) r.continuous_actions.data()[j] = normal(rng);
  }
  r.log_prob.setZero(n);
  r.value.resize(n);
  r.reward.resize(n);
  for (int j = 0; j < n; ++j) {
    r.value[j] = normal(rng);
    r.reward[j] = normal(rng);
  }
  r.terminated.assign(static_cast<std::size_t>(n), 0);
  r.truncated.assign(static_cast<std::size_t>(n), 0);
  r.final_value.setZero(n);
  r.terminated[3 * kEnvs + 0] = 1;
  r.truncated[8 * kEnvs + 0] = 1;
  r.final_value[8 * kEnvs + 0] = 2.5f;
  r.terminated[10 * kEnvs + 1] = 1;
  r.last_value = Eigen::VectorXf::Constant(kEnvs, 100.0f);  // never used: nothing bootstraps at the cut
  r.last_obs.setZero(kObs, kEnvs);
  return r;
}

// G_t by brute force: the discounted rewards to the step that ends the episode, plus
// gamma^(L+1) V(final observation) when that step was truncated; nullopt if no step ends it.
std::optional<double> mc_return(const core::Rollout& r, int t, int i, double gamma) {
  double g = 0, w = 1;
  for (int s = t; s < r.steps; ++s) {
    const int n = s * r.envs + i;
    g += w * r.reward[n];
    w *= gamma;
    if (r.terminated[n]) return g;
    if (r.truncated[n]) return g + w * r.final_value[n];
  }
  return std::nullopt;
}

struct Used {
  std::vector<int> steps;  // column indices of the complete steps
  VecD g, adv;
};

Used used_steps(const core::Rollout& r, double gamma, bool normalize) {
  Used u;
  std::vector<double> g;
  for (int n = 0; n < r.size(); ++n) {
    if (auto ret = mc_return(r, n / r.envs, n % r.envs, gamma)) {
      u.steps.push_back(n);
      g.push_back(*ret);
    }
  }
  const auto m = static_cast<Eigen::Index>(g.size());
  u.g = Eigen::Map<VecD>(g.data(), m);
  u.adv.resize(m);
  for (Eigen::Index j = 0; j < m; ++j) u.adv[j] = u.g[j] - r.value[u.steps[static_cast<std::size_t>(j)]];
  if (normalize) {
    const double mean = u.adv.mean();
    const double sd = std::sqrt((u.adv.array() - mean).square().mean());
    u.adv = (u.adv.array() - mean) / (sd + 1e-8);
  }
  return u;
}

// The loss in double, one sample at a time: -mean(A log pi(a | s)) - ent_coef mean(H).
double reference_loss(const NetD& pi, const VecD& log_std, bool discrete, const core::Rollout& r,
                      const Used& u, double ent_coef) {
  double total = 0;
  const auto m = static_cast<double>(u.steps.size());
  for (std::size_t j = 0; j < u.steps.size(); ++j) {
    const int n = u.steps[j];
    NetD::Cache cache;
    const MatD out = pi.forward(r.obs.col(n).cast<double>(), cache);
    double log_pi = 0, entropy = 0;
    if (discrete) {
      const double mx = out.maxCoeff();
      const double lse = mx + std::log((out.array() - mx).exp().sum());
      log_pi = out(r.discrete_actions[static_cast<std::size_t>(n)], 0) - lse;
      for (Eigen::Index a = 0; a < out.rows(); ++a) {
        const double lp = out(a, 0) - lse;
        entropy -= std::exp(lp) * lp;
      }
    } else {
      for (Eigen::Index d = 0; d < out.rows(); ++d) {
        const double z = (r.continuous_actions(d, n) - out(d, 0)) / std::exp(log_std[d]);
        log_pi += -0.5 * z * z - log_std[d] - 0.5 * std::log(2 * std::numbers::pi);
        entropy += 0.5 + 0.5 * std::log(2 * std::numbers::pi) + log_std[d];
      }
    }
    total += -u.adv[static_cast<Eigen::Index>(j)] * log_pi / m - ent_coef * entropy / m;
  }
  return total;
}

// The first moment of each of the learner's Adam optimizers (policy, log_std, baseline),
// decoded from its state: i64 step count, then the moment as floats.
std::vector<Eigen::VectorXf> first_moments(const learner::Reinforce& learner, core::ActorCritic& p) {
  core::io::Writer state;
  learner.save_state(state);
  core::nn::Adam pi(p.policy().num_params(), {}), ls(p.log_std().size(), {}), vf(p.value_net().num_params(), {});
  std::mt19937_64 rng;
  core::io::Reader in(state.bytes(), "reinforce state");
  learner::read_adam_state(in, "reinforce", 1, rng, {&pi, &ls, &vf});
  std::vector<Eigen::VectorXf> moments;
  for (const core::nn::Adam* opt : {&pi, &ls, &vf}) {
    core::io::Writer w;
    opt->save_state(w);
    core::io::Reader r(w.bytes(), "adam");
    r.i64("t");
    const std::vector<float> m = r.floats("m", 1 << 20);
    moments.push_back(Eigen::Map<const Eigen::VectorXf>(m.data(), static_cast<Eigen::Index>(m.size())));
  }
  return moments;
}

// Central differences of f over every entry of `v`, against `grad`, within a tolerance relative
// to the gradient's largest entry (the learner computes in float).
template <class F>
void expect_gradient(VecD& v, const Eigen::VectorXf& grad, F f, const char* what) {
  ASSERT_EQ(v.size(), grad.size());
  VecD fd(v.size());
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    const double saved = v[i];
    v[i] = saved + 1e-6;
    const double up = f();
    v[i] = saved - 1e-6;
    const double down = f();
    v[i] = saved;
    fd[i] = (up - down) / 2e-6;
  }
  const double scale = fd.cwiseAbs().maxCoeff();
  ASSERT_GT(scale, 1e-3) << what;
  for (Eigen::Index i = 0; i < v.size(); ++i) EXPECT_NEAR(grad[i], fd[i], 1e-4 * scale + 1e-6) << what << " " << i;
}

NetD as_double(const core::nn::Mlp<float>& net) {
  NetD d(net.spec());
  d.params() = net.params().cast<double>();
  return d;
}

}  // namespace

TEST(Reinforce, PolicyGradientMatchesFiniteDifferencesOfTheReferenceLoss) {
  for (bool discrete : {true, false}) {
    for (bool normalize : {false, true}) {
      SCOPED_TRACE(std::string(discrete ? "discrete" : "gaussian") + (normalize ? ", normalized" : ", raw"));
      core::ActorCritic policy(spec(discrete), 7);
      core::ActorCritic before = policy;
      const core::Rollout r = rollout(policy.spec(), 11);
      learner::ReinforceConfig c;
      c.gamma = 0.9f;
      c.ent_coef = 0.05f;
      c.vf_epochs = 0;
      c.normalize_advantage = normalize;
      c.learning_rate = 1e-3f;
      learner::Reinforce learner(policy, c, 3);
      const learner::ReinforceStats stats = learner.update(r, 1.0f);
      const Used u = used_steps(r, c.gamma, normalize);
      EXPECT_FLOAT_EQ(stats.used_fraction, static_cast<float>(u.steps.size()) / static_cast<float>(r.size()));

      const std::vector<Eigen::VectorXf> m = first_moments(learner, policy);
      const float one_minus_beta1 = 1.0f - core::nn::AdamOptions{}.beta1;
      const Eigen::VectorXf pi_grad = m[0] / one_minus_beta1, ls_grad = m[1] / one_minus_beta1;

      NetD pi = as_double(before.policy());
      VecD log_std = before.log_std().cast<double>();
      auto loss = [&] { return reference_loss(pi, log_std, discrete, r, u, c.ent_coef); };
      EXPECT_NEAR(stats.policy_loss, reference_loss(pi, log_std, discrete, r, u, 0.0), 1e-4);
      expect_gradient(pi.params(), pi_grad, loss, "policy param");
      if (!discrete) expect_gradient(log_std, ls_grad, loss, "log_std");

      // Adam's first step moves every parameter by lr g / (|g| + eps): against the gradient.
      const Eigen::VectorXf step = policy.policy().params() - before.policy().params();
      for (Eigen::Index i = 0; i < step.size(); ++i) {
        const double expected = -c.learning_rate * pi_grad[i] / (std::abs(pi_grad[i]) + 1e-8);
        EXPECT_NEAR(step[i], expected, 5e-7) << i;
      }
      EXPECT_EQ(policy.value_net().params(), before.value_net().params());  // vf_epochs 0
    }
  }
}

TEST(Reinforce, BaselineIsFittedTowardTheMonteCarloReturns) {
  core::ActorCritic policy(spec(true), 5);
  const core::Rollout r = rollout(policy.spec(), 12);
  learner::ReinforceConfig c;
  c.gamma = 0.9f;
  c.vf_epochs = 200;
  c.vf_minibatch = 1 << 20;  // the whole set at once
  c.vf_learning_rate = 1e-2f;
  const Used u = used_steps(r, c.gamma, false);
  auto value_error = [&] {
    double total = 0;
    for (std::size_t j = 0; j < u.steps.size(); ++j) {
      Eigen::VectorXf v;
      policy.value(r.obs.col(u.steps[j]), v);
      total += 0.5 * std::pow(v[0] - u.g[static_cast<Eigen::Index>(j)], 2);
    }
    return total / static_cast<double>(u.steps.size());
  };
  const double error_before = value_error();
  learner::Reinforce learner(policy, c, 3);
  const learner::ReinforceStats stats = learner.update(r, 1.0f);
  const double error_after = value_error();
  EXPECT_LT(error_after, 0.1 * error_before) << error_before << " -> " << error_after;
  EXPECT_GT(stats.value_loss, error_after);  // the mean over the passes, from the start
  EXPECT_GT(error_before, 0.1);
}

TEST(Reinforce, StepsAfterEachEnvsLastEpisodeEndAreLeftOut) {
  for (bool discrete : {true, false}) {
    core::ActorCritic a(spec(discrete), 9);
    core::ActorCritic b = a;
    const core::Rollout r = rollout(a.spec(), 13);
    core::Rollout changed = r;
    // Env 0 after its truncation at step 8, env 1 after step 10, all of env 2: whatever is
    // there changes nothing.
    std::mt19937 rng(14);
    std::normal_distribution<float> normal(0.0f, 10.0f);
    int tail = 0;
    for (int t = 0; t < kSteps; ++t) {
      for (int i = 0; i < kEnvs; ++i) {
        if (!((i == 0 && t > 8) || (i == 1 && t > 10) || i == 2)) continue;
        const int n = t * kEnvs + i;
        changed.reward[n] = 1000.0f * normal(rng);
        changed.value[n] = normal(rng);
        for (int d = 0; d < kObs; ++d) changed.obs(d, n) = normal(rng);
        if (discrete) changed.discrete_actions[static_cast<std::size_t>(n)] = (r.discrete_actions[static_cast<std::size_t>(n)] + 1) % 3;
        if (!discrete) changed.continuous_actions.col(n).array() += 5.0f;
        ++tail;
      }
    }
    ASSERT_EQ(tail, 3 + 1 + kSteps);
    learner::ReinforceConfig c;
    c.vf_minibatch = 4;
    learner::Reinforce la(a, c, 3), lb(b, c, 3);
    const learner::ReinforceStats sa = la.update(r, 1.0f), sb = lb.update(changed, 1.0f);
    EXPECT_FLOAT_EQ(sa.used_fraction, static_cast<float>(r.size() - tail) / static_cast<float>(r.size()));
    EXPECT_EQ(a.policy().params(), b.policy().params());
    EXPECT_EQ(a.log_std(), b.log_std());
    EXPECT_EQ(a.value_net().params(), b.value_net().params());
    EXPECT_EQ(sa.policy_loss, sb.policy_loss);
    EXPECT_EQ(sa.value_loss, sb.value_loss);
    // And the steps that are used do matter.
    core::Rollout used_changed = r;
    used_changed.reward[0] += 1.0f;
    core::ActorCritic d = core::ActorCritic(spec(discrete), 9);
    learner::Reinforce ld(d, c, 3);
    ld.update(used_changed, 1.0f);
    EXPECT_NE(a.policy().params(), d.policy().params());
  }
}

TEST(Reinforce, ARolloutWithNoEpisodeEndChangesNothing) {
  core::ActorCritic policy(spec(true), 2);
  core::ActorCritic before = policy;
  core::Rollout r = rollout(policy.spec(), 15);
  std::fill(r.terminated.begin(), r.terminated.end(), 0);
  std::fill(r.truncated.begin(), r.truncated.end(), 0);
  learner::Reinforce learner(policy, {}, 3);
  const learner::ReinforceStats stats = learner.update(r, 1.0f);
  EXPECT_EQ(stats.used_fraction, 0.0f);
  EXPECT_EQ(policy.policy().params(), before.policy().params());
  EXPECT_EQ(policy.value_net().params(), before.value_net().params());
}

namespace {

std::unique_ptr<learner::Algorithm> configure(const std::string& yaml) {
  core::ConfigNode root = core::ConfigNode::load_string(yaml, "test.yaml");
  std::unique_ptr<learner::Algorithm> a = learner::find_algorithm("reinforce").configure(root.child("reinforce"));
  root.expect_all_used();
  return a;
}

}  // namespace

TEST(ReinforceConfig, RefusesHostileValues) {
  EXPECT_NO_THROW(configure("reinforce: {n_steps: 2048, gamma: 0.99, ent_coef: 0.01, vf_epochs: 0}"));
  for (const char* key : {"gamma", "learning_rate", "vf_learning_rate", "ent_coef", "max_grad_norm"}) {
    for (const char* bad : {".nan", "-1", ".inf", "-.inf", "abc"}) {
      EXPECT_THROW(configure(std::string("reinforce: {") + key + ": " + bad + "}"), core::ConfigError) << key << " " << bad;
    }
  }
  for (const char* key : {"n_steps", "vf_epochs", "vf_minibatch"}) {
    for (const char* bad : {".nan", "-1", "1.5", "abc"}) {
      EXPECT_THROW(configure(std::string("reinforce: {") + key + ": " + bad + "}"), core::ConfigError) << key << " " << bad;
    }
  }
  EXPECT_THROW(configure("reinforce: {gamma: 1.5}"), core::ConfigError);
  EXPECT_THROW(configure("reinforce: {learning_rate: 0}"), core::ConfigError);
  EXPECT_THROW(configure("reinforce: {n_steps: 0}"), core::ConfigError);
  EXPECT_THROW(configure("reinforce: {vf_minibatch: 0}"), core::ConfigError);
  EXPECT_THROW(configure("reinforce: {normalize_advantage: 3}"), core::ConfigError);
  EXPECT_THROW(configure("reinforce: {unknown_key: 1}"), core::ConfigError);
}
