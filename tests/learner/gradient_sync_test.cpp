// Data-parallel learners (learner/gradient_sync.hpp): two learners, each on half of every
// batch, their gradients and batch statistics combined through a group, make the updates one
// learner makes on the whole batches (to float rounding), and stay identical to each other
// (exactly): DQN (prioritized importance weights, so the whole batch's largest weight matters)
// and PPO (advantage normalization over the whole minibatch, several epochs). Each with both
// groups: the in-process reference, and learner processes' LearnerGroup over DDS
// (learner/node/learner_group.hpp: two members, each on its own participant, in one process).
#include "learner/gradient_sync.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <latch>
#include <random>
#include <thread>

#include "actor/rollout_collector.hpp"
#include "core/config.hpp"
#include "envs/registry.hpp"
#include "core/dds/participant.hpp"
#include "learner/algorithm.hpp"
#include "learner/node/learner_group.hpp"
#include "small_problem.hpp"

using namespace ddsrl;

namespace {

TEST(InProcessSyncGroup, EveryMemberGetsTheCombinedValues) {
  learner::InProcessSyncGroup group(3);
  std::vector<std::vector<double>> got(3);
  std::vector<double> maxima(3);
  std::vector<std::thread> threads;
  for (int m = 0; m < 3; ++m) {
    threads.emplace_back([&, m] {
      for (int round = 0; round < 50; ++round) {  // rounds in a row: none overtakes another
        std::vector<double> v = {double(m), double(m * m), double(round)};
        group.member(m).combine(learner::GradientSync::Op::kSum, v);
        if (round == 49) got[m] = v;
      }
      Eigen::VectorXf g(2);
      g << float(m), 3.0f;
      group.member(m).mean(g);
      EXPECT_FLOAT_EQ(g[0], 1.0f);
      EXPECT_FLOAT_EQ(g[1], 3.0f);
      maxima[m] = group.member(m).max(-double(m));
    });
  }
  for (auto& t : threads) t.join();
  for (int m = 0; m < 3; ++m) {
    EXPECT_EQ(got[m], (std::vector<double>{3, 5, 3 * 49}));
    EXPECT_EQ(maxima[m], 0.0);
  }
}

using testing_learner::small_problem;

// Runs train(l, sync, begin) for members 0 and 1 of a group, each on its own thread:
// "in_process", or "dds" (each member a LearnerGroup on its own participant, formed before it
// trains). train calls begin(model) before each update: the DDS group's rounds then carry the
// fingerprint of the member's weights, which the members compare.
using Begin = std::function<void(const core::Model&)>;
using Train = std::function<void(int member, learner::GradientSync& sync, const Begin& begin)>;
void with_two_members(const std::string& kind, const Train& train) {
  std::vector<std::thread> threads;
  if (kind == "in_process") {
    learner::InProcessSyncGroup group(2);
    for (int l = 0; l < 2; ++l) threads.emplace_back([&, l] { train(l, group.member(l), [](const core::Model&) {}); });
    for (auto& t : threads) t.join();
    return;
  }
  const std::string run = "sync-" + std::to_string(getpid());
  const int domain = 60 + static_cast<int>(getpid() % 10);  // 60-69: no other test uses them (tests/CMakeLists.txt)
  std::latch done(2);  // a member's last values must reach the other before its writer goes
  for (int l = 0; l < 2; ++l) {
    threads.emplace_back([&, l] {
      core::dds::Participant participant({DDSRL_SOURCE_DIR "/deploy/qos/default.xml", domain, run, "learner-" + std::to_string(l)});
      learner::LearnerGroup::Options o;
      o.listen = std::chrono::milliseconds(300);
      o.heartbeat = std::chrono::milliseconds(50);
      learner::LearnerGroup group(participant, {run, "learner", static_cast<std::uint32_t>(l), 1}, o);
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
      while (group.advance([] { return std::vector<std::uint8_t>{1}; }, [](const std::vector<std::uint8_t>&) {}) !=
                 learner::LearnerGroup::Phase::kMember &&
             std::chrono::steady_clock::now() < deadline) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));  // polling a condition, with a deadline
      }
      EXPECT_EQ(group.phase(), learner::LearnerGroup::Phase::kMember) << "member " << l << " joined no group";
      if (group.phase() == learner::LearnerGroup::Phase::kMember) {
        // Learner 1 joins when learner 0 has formed the group: wait until both are members.
        while (group.members() < 2 && std::chrono::steady_clock::now() < deadline) {
          group.advance([] { return std::vector<std::uint8_t>{1}; }, [](const std::vector<std::uint8_t>&) {});
          std::this_thread::sleep_for(std::chrono::milliseconds(10));
        }
        EXPECT_EQ(group.members(), 2);
        train(l, group, [&](const core::Model& m) {
          std::vector<float> w;
          m.get_weights(w);
          group.begin_update(learner::weights_fingerprint(w));
        });
        EXPECT_EQ(group.members(), 2) << "no member was left out: the weights stayed the same";
      }
      done.arrive_and_wait();
    });
  }
  for (auto& t : threads) t.join();
}

class GradientSync : public testing::TestWithParam<std::string> {};

std::shared_ptr<learner::Algorithm> algorithm(const std::string& name, const std::string& section) {
  core::ConfigNode root = core::ConfigNode::load_string(name + ": " + section + "\n", "test.yaml");
  return learner::find_algorithm(name).configure(root.child(name));
}

std::vector<float> weights(const core::Model& m) {
  std::vector<float> w;
  m.get_weights(w);
  return w;
}

// Columns [from, from + n) of a batch.
core::TransitionBatch part(const core::TransitionBatch& b, int from, int n) {
  core::TransitionBatch out;
  out.obs = b.obs.middleCols(from, n);
  out.next_obs = b.next_obs.middleCols(from, n);
  out.action = b.action.middleCols(from, n);
  out.reward = b.reward.segment(from, n);
  out.discount = b.discount.segment(from, n);
  out.keys.assign(b.keys.begin() + from, b.keys.begin() + from + n);
  out.probabilities.assign(b.probabilities.begin() + from, b.probabilities.begin() + from + n);
  out.table_size = b.table_size;
  return out;
}

void expect_near(const std::vector<float>& a, const std::vector<float>& b, const char* what) {
  ASSERT_EQ(a.size(), b.size());
  double worst = 0, scale = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    worst = std::max(worst, static_cast<double>(std::abs(a[i] - b[i])));
    scale = std::max(scale, static_cast<double>(std::abs(a[i])));
  }
  EXPECT_LT(worst, 1e-5 * std::max(1.0, scale)) << what << ": largest difference " << worst;
}

TEST_P(GradientSync, TwoDqnLearnersOnHalvesMakeTheWholeBatchesUpdates) {
  const auto dqn = algorithm("dqn", "{batch_size: 64, sampler: prioritized, target_update_every: 2, learning_rate: 0.01}");
  auto env = envs::make_vector_env("CartPole-v1", 1);
  const learner::Problem p = small_problem(*env);
  std::mt19937_64 rng(5);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  std::uniform_real_distribution<double> prob(0.001, 0.05);
  std::vector<core::TransitionBatch> data(6);
  for (auto& b : data) {
    const int n = 64;
    b.obs = Eigen::MatrixXf::NullaryExpr(4, n, [&] { return normal(rng); });
    b.next_obs = Eigen::MatrixXf::NullaryExpr(4, n, [&] { return normal(rng); });
    b.action = Eigen::MatrixXf::NullaryExpr(1, n, [&] { return static_cast<float>(rng() % 2); });
    b.reward = Eigen::VectorXf::NullaryExpr(n, [&] { return normal(rng); });
    b.discount = Eigen::VectorXf::Constant(n, 0.99f);
    for (int j = 0; j < n; ++j) {
      b.keys.push_back(static_cast<core::Key>(j));
      b.probabilities.push_back(prob(rng));  // unequal: the whole batch's largest weight matters
    }
    b.table_size = 1000;
  }
  // One learner on the whole batches.
  auto whole_model = dqn->make_model(p, 3);
  auto whole = dqn->make_transition_learner(*whole_model, p, 3);
  std::vector<double> priorities;
  core::Metrics metrics;
  std::vector<double> whole_priorities;
  for (const auto& b : data) {
    whole->learn(b, 0.5f, priorities, metrics);
    whole_priorities.insert(whole_priorities.end(), priorities.begin(), priorities.end());
  }
  // Two on halves.
  std::vector<std::unique_ptr<core::Model>> models;
  std::vector<std::vector<double>> part_priorities(2);
  for (int l = 0; l < 2; ++l) models.push_back(dqn->make_model(p, 3));
  with_two_members(GetParam(), [&](int l, learner::GradientSync& sync, const Begin& begin) {
    auto learner = dqn->make_transition_learner(*models[l], p, 3);
    ASSERT_TRUE(learner->set_gradient_sync(&sync));
    std::vector<double> pr;
    core::Metrics m;
    for (const auto& b : data) {
      begin(*models[l]);
      learner->learn(part(b, 32 * l, 32), 0.5f, pr, m);
      part_priorities[l].insert(part_priorities[l].end(), pr.begin(), pr.end());
    }
  });
  EXPECT_EQ(weights(*models[0]), weights(*models[1])) << "the learners' weights stay identical";
  expect_near(weights(*models[0]), weights(*whole_model), "two learners against one");
  // Each learner's priorities are its own half's, as the one learner's for those transitions.
  for (std::size_t u = 0; u < data.size(); ++u) {
    for (int j = 0; j < 64; ++j) {
      const double mine = part_priorities[j / 32][u * 32 + j % 32];
      EXPECT_NEAR(mine, whole_priorities[u * 64 + j], 1e-4 * std::max(1.0, whole_priorities[u * 64 + j]));
    }
  }
}

// Two 1-env rollouts side by side (index t K + k), as the learner node lays out its chunks.
core::Rollout side_by_side(const core::Rollout& a, const core::Rollout& b) {
  core::Rollout r;
  r.steps = a.steps;
  r.envs = 2;
  const int n = 2 * a.steps, d = static_cast<int>(a.obs.rows());
  r.obs.resize(d, n);
  r.log_prob.resize(n);
  r.value.resize(n);
  r.reward.resize(n);
  r.final_value.resize(n);
  r.discrete_actions.resize(n);
  r.terminated.resize(n);
  r.truncated.resize(n);
  for (int t = 0; t < a.steps; ++t) {
    for (int k = 0; k < 2; ++k) {
      const core::Rollout& s = k == 0 ? a : b;
      const int i = t * 2 + k;
      r.obs.col(i) = s.obs.col(t);
      r.log_prob[i] = s.log_prob[t];
      r.value[i] = s.value[t];
      r.reward[i] = s.reward[t];
      r.final_value[i] = s.final_value[t];
      r.discrete_actions[i] = s.discrete_actions[t];
      r.terminated[i] = s.terminated[t];
      r.truncated[i] = s.truncated[t];
    }
  }
  r.last_value.resize(2);
  r.last_value << a.last_value[0], b.last_value[0];
  r.last_obs.resize(d, 2);
  r.last_obs << a.last_obs, b.last_obs;
  return r;
}

TEST_P(GradientSync, TwoPpoLearnersOnHalvesMakeTheWholeRolloutsUpdates) {
  // Each epoch one minibatch of the whole rollout (each learner's half of it), so that the
  // shuffle does not decide which steps meet in a minibatch.
  const std::string common = "n_steps: 64, epochs: 3, learning_rate: 0.001, normalize_advantage: true, target_kl: 1.0";
  const auto whole_ppo = algorithm("ppo", "{" + common + ", minibatch_size: 128}");
  const auto part_ppo = algorithm("ppo", "{" + common + ", minibatch_size: 64}");
  auto env0 = envs::make_vector_env("CartPole-v1", 1), env1 = envs::make_vector_env("CartPole-v1", 1);
  const learner::Problem p = small_problem(*env0);
  auto behaviour_model = whole_ppo->make_model(p, 99);
  auto& behaviour = dynamic_cast<core::ActorCritic&>(*behaviour_model);
  actor::RolloutCollector c0(*env0, behaviour, 64, 1), c1(*env1, behaviour, 64, 2);
  std::vector<std::array<core::Rollout, 2>> parts(3);
  std::vector<core::Rollout> wholes;
  for (auto& pr : parts) {
    c0.collect(pr[0]);
    c1.collect(pr[1]);
    wholes.push_back(side_by_side(pr[0], pr[1]));
  }
  auto whole_model = whole_ppo->make_model(p, 3);
  auto whole = whole_ppo->make_rollout_learner(*whole_model, p, 3);
  core::Metrics metrics;
  for (const auto& r : wholes) whole->learn(r, 1.0f, metrics);

  std::vector<std::unique_ptr<core::Model>> models;
  for (int l = 0; l < 2; ++l) models.push_back(part_ppo->make_model(p, 3));
  with_two_members(GetParam(), [&](int l, learner::GradientSync& sync, const Begin& begin) {
    auto learner = part_ppo->make_rollout_learner(*models[l], p, 3);
    ASSERT_TRUE(learner->set_gradient_sync(&sync));
    core::Metrics m;
    for (const auto& pr : parts) {
      begin(*models[l]);
      learner->learn(pr[static_cast<std::size_t>(l)], 1.0f, m);
    }
  });
  EXPECT_EQ(weights(*models[0]), weights(*models[1])) << "the learners' weights stay identical";
  expect_near(weights(*models[0]), weights(*whole_model), "two learners against one");
}

INSTANTIATE_TEST_SUITE_P(Groups, GradientSync, testing::Values("in_process", "dds"));

TEST(GradientSyncAlgorithms, AnAlgorithmThatCannotSaysSo) {
  const auto a2c = algorithm("a2c", "{}");
  auto env = envs::make_vector_env("CartPole-v1", 1);
  const learner::Problem p = small_problem(*env);
  auto model = a2c->make_model(p, 1);
  auto learner = a2c->make_rollout_learner(*model, p, 1);
  learner::InProcessSyncGroup group(1);
  EXPECT_FALSE(learner->set_gradient_sync(&group.member(0)));
  EXPECT_TRUE(learner->set_gradient_sync(nullptr));
}

}  // namespace
