// core/wire: weights and rollouts survive the trip through the wire types, and weights of
// another layout are refused with a reason.
#include <gtest/gtest.h>

#include "core/wire.hpp"

using namespace ddsrl;

namespace {
core::PolicySpec spec(std::vector<int> hidden, bool discrete = true) {
  core::PolicySpec s;
  s.obs_dim = 4;
  s.discrete = discrete;
  s.action_dim = 2;
  s.hidden = std::move(hidden);
  return s;
}

core::Rollout rollout(int T, int K, float base) {
  core::Rollout r;
  r.steps = T;
  r.envs = K;
  const int n = T * K;
  r.obs = Eigen::MatrixXf::Constant(4, n, base);
  for (int i = 0; i < n; ++i) r.obs(0, i) = base + static_cast<float>(i);
  r.discrete_actions.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) r.discrete_actions[static_cast<std::size_t>(i)] = i % 2;
  r.log_prob = Eigen::VectorXf::LinSpaced(n, base, base + 1);
  r.value = Eigen::VectorXf::LinSpaced(n, base + 2, base + 3);
  r.reward = Eigen::VectorXf::Constant(n, base);
  r.final_value = Eigen::VectorXf::Zero(n);
  r.terminated.assign(static_cast<std::size_t>(n), 0);
  r.truncated.assign(static_cast<std::size_t>(n), 0);
  r.terminated[1] = 1;
  r.truncated[2] = 1;
  r.final_value(2) = base + 9;
  r.last_value = Eigen::VectorXf::Constant(K, base + 5);
  return r;
}
}  // namespace

TEST(Wire, ActorCriticWeightsRoundTrip) {
  core::ActorCritic a(spec({16, 16}), 1), b(spec({16, 16}), 2);
  ASSERT_NE(a.policy().params(), b.policy().params());
  msg::Parameters p;
  core::wire::pack(a, p);
  EXPECT_EQ(core::wire::unpack(p, b), "");
  EXPECT_EQ(a.policy().params(), b.policy().params());
  EXPECT_EQ(a.value_net().params(), b.value_net().params());
}

TEST(Wire, WeightsOfAnotherLayoutAreRefusedWithAReason) {
  core::ActorCritic a(spec({16, 16}), 1), b(spec({32}), 2);
  msg::Parameters p;
  core::wire::pack(a, p);
  const Eigen::VectorXf before = b.policy().params();
  const std::string why = core::wire::unpack(p, b);
  EXPECT_NE(why.find("does not match"), std::string::npos) << why;
  EXPECT_EQ(b.policy().params(), before);
  // A tampered hash, and a truncated weight vector, are refused too.
  core::ActorCritic c(spec({16, 16}), 3);
  msg::Parameters q = p;
  q.layout().hash(q.layout().hash() + 1);
  EXPECT_NE(core::wire::unpack(q, c), "");
  q = p;
  q.weights().pop_back();
  EXPECT_NE(core::wire::unpack(q, c), "");
  q = p;
  q.weights()[0] = NAN;
  EXPECT_NE(core::wire::unpack(q, c), "");
}

TEST(Wire, QNetworkLayoutIncludesTheDuelingHead) {
  core::nn::MlpSpec s{{4, 8, 3}, core::nn::Activation::kRelu, core::nn::Activation::kIdentity};
  core::nn::Mlp<float> q(s), r(s);
  msg::Parameters p;
  core::wire::pack(q, /*dueling=*/true, p);
  EXPECT_NE(core::wire::unpack(p, r, /*dueling=*/false), "");
  EXPECT_EQ(core::wire::unpack(p, r, /*dueling=*/true), "");
}

TEST(Wire, RolloutChunksSitSideBySide) {
  const core::Rollout a = rollout(3, 2, 0.0f), b = rollout(3, 1, 100.0f);
  msg::Experience ma, mb;
  core::wire::to_message(a, true, ma);
  core::wire::to_message(b, true, mb);
  core::Rollout merged;
  core::wire::from_messages({&ma, &mb}, true, merged);
  ASSERT_EQ(merged.steps, 3);
  ASSERT_EQ(merged.envs, 3);
  for (int t = 0; t < 3; ++t) {
    for (int i = 0; i < 2; ++i) {  // chunk a's env i is env i
      EXPECT_EQ(merged.obs(0, t * 3 + i), a.obs(0, t * 2 + i));
      EXPECT_EQ(merged.log_prob(t * 3 + i), a.log_prob(t * 2 + i));
      EXPECT_EQ(merged.terminated[static_cast<std::size_t>(t * 3 + i)], a.terminated[static_cast<std::size_t>(t * 2 + i)]);
      EXPECT_EQ(merged.final_value(t * 3 + i), a.final_value(t * 2 + i));
    }
    EXPECT_EQ(merged.obs(0, t * 3 + 2), b.obs(0, t));  // chunk b's env 0 is env 2
    EXPECT_EQ(merged.value(t * 3 + 2), b.value(t));
    EXPECT_EQ(merged.discrete_actions[static_cast<std::size_t>(t * 3 + 2)], b.discrete_actions[static_cast<std::size_t>(t)]);
  }
  EXPECT_EQ(merged.last_value(0), a.last_value(0));
  EXPECT_EQ(merged.last_value(2), b.last_value(0));
  msg::Experience other = mb;
  other.steps(4);
  EXPECT_THROW(core::wire::from_messages({&ma, &other}, true, merged), std::invalid_argument);
}
