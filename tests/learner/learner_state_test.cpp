// Learner state, exactly (learner/learner.hpp, "State"): train N updates, snapshot the model
// and the learner into a snapshot file, train M more; restore a new model and a new learner
// (made from the same config) from the file and train the same M updates on the same data:
// every weight, every optimizer moment, the target network, the generators and the metrics
// must come out bit-identical, for every algorithm, discrete and continuous where it applies.
// A learner restored without its state must not (the test can fail). And a state of another
// algorithm, or a truncated one, is refused with the learner left as it was.
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "actor/rollout_collector.hpp"
#include "core/config.hpp"
#include "core/io/snapshot_file.hpp"
#include "envs/registry.hpp"
#include "learner/algorithm.hpp"
#include "small_problem.hpp"

using namespace ddsrl;

namespace {

struct Case {
  std::string name;       // for the test's name
  std::string env;
  std::string algorithm;
  std::string section;    // the algorithm's config section (YAML flow mapping)
};

std::ostream& operator<<(std::ostream& out, const Case& c) { return out << c.name; }

constexpr int kBefore = 4, kAfter = 4;  // updates before and after the snapshot

using testing_learner::small_problem;

// The whole state of a model and a learner as bytes: equal bytes, equal state.
template <class Learner>
std::vector<std::uint8_t> snapshot(const core::Model& model, const Learner& learner) {
  core::io::SnapshotBuilder file("learner");
  core::write_model(file.section("model"), model);
  learner.save_state(file.section("learner"));
  return file.finish();
}

// A truncated state is refused and leaves the learner as it was.
template <class Learner>
void expect_refusal_changes_nothing(const core::Model& model, Learner& learner) {
  const std::vector<std::uint8_t> before = snapshot(model, learner);
  core::io::Writer full;
  learner.save_state(full);
  core::io::Reader cut(full.bytes().first(full.size() - 5));
  EXPECT_THROW(learner.load_state(cut), core::io::FormatError);
  EXPECT_EQ(snapshot(model, learner), before);
}

std::string metrics_text(const core::Metrics& m) {
  std::string s;
  for (const auto& [name, value] : m) {
    double v = value;
    std::uint64_t bits = 0;
    std::memcpy(&bits, &v, sizeof bits);
    s += name + "=" + std::to_string(bits) + ";";
  }
  return s;
}

// Synthetic sampled batches over the env's spaces (what a table hands out), fixed by `seed`.
std::vector<core::TransitionBatch> batches(const learner::Problem& p, int count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  std::uniform_int_distribution<int> action(0, p.network.action_dim - 1);
  std::uniform_real_distribution<double> prob(0.001, 0.05);
  std::vector<core::TransitionBatch> out(static_cast<std::size_t>(count));
  for (auto& b : out) {
    const int n = 32, d = p.network.obs_dim;
    b.obs.resize(d, n);
    b.next_obs.resize(d, n);
    const bool box = !p.network.discrete;
    const int rows = box ? p.network.action_dim : 1;
    b.action.resize(rows, n);
    b.reward.resize(n);
    b.discount.resize(n);
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < d; ++i) {
        b.obs(i, j) = normal(rng);
        b.next_obs(i, j) = normal(rng);
      }
      for (int i = 0; i < rows; ++i) {
        const float u = std::uniform_real_distribution<float>(0.0f, 1.0f)(rng);  // inside the box
        b.action(i, j) = box ? p.action_low[i] + u * (p.action_high[i] - p.action_low[i]) : static_cast<float>(action(rng));
      }
      b.reward[j] = normal(rng);
      b.discount[j] = j % 7 == 0 ? 0.0f : 0.99f;
      b.keys.push_back(static_cast<core::Key>(j + 1));
      b.probabilities.push_back(prob(rng));
    }
    b.table_size = 1000;
  }
  return out;
}

class LearnerState : public ::testing::TestWithParam<Case> {};

}  // namespace

TEST_P(LearnerState, RestoredLearnerMakesBitIdenticalUpdates) {
  const Case& c = GetParam();
  core::ConfigNode root = core::ConfigNode::load_string(c.algorithm + ": " + c.section + "\n", "test.yaml");
  const auto algorithm = learner::find_algorithm(c.algorithm).configure(root.child(c.algorithm));
  auto env = envs::make_vector_env(c.env, 2);
  const learner::Problem p = small_problem(*env);
  constexpr std::uint64_t kSeed = 11;
  auto model = algorithm->make_model(p, kSeed);

  if (algorithm->experience() == core::ExperienceKind::kRollouts) {
    // The rollouts come from a fixed behaviour policy, so both runs see the same data.
    auto behaviour_model = algorithm->make_model(p, 99);
    auto& behaviour = dynamic_cast<core::ActorCritic&>(*behaviour_model);
    actor::RolloutCollector collector(*env, behaviour, 64, 3);
    std::vector<core::Rollout> data(kBefore + kAfter);
    for (auto& r : data) collector.collect(r);

    auto learner = algorithm->make_rollout_learner(*model, p, kSeed);
    core::Metrics metrics;
    for (int i = 0; i < kBefore; ++i) learner->learn(data[i], 1.0f - 0.1f * i, metrics);
    const std::vector<std::uint8_t> file = snapshot(*model, *learner);
    std::string metrics_a;
    for (int i = kBefore; i < kBefore + kAfter; ++i) {
      learner->learn(data[i], 1.0f - 0.1f * i, metrics);
      metrics_a += metrics_text(metrics);
    }

    const core::io::SnapshotFile parsed = core::io::SnapshotFile::parse(file, "memory", "learner");
    core::io::Reader model_in = parsed.section("model");
    auto restored = core::read_model(model_in);
    model_in.expect_end("the model");
    auto learner_b = algorithm->make_rollout_learner(*restored, p, kSeed);
    core::io::Reader state_in = parsed.section("learner");
    learner_b->load_state(state_in);
    state_in.expect_end("the learner state");
    std::string metrics_b;
    for (int i = kBefore; i < kBefore + kAfter; ++i) {
      learner_b->learn(data[i], 1.0f - 0.1f * i, metrics);
      metrics_b += metrics_text(metrics);
    }
    EXPECT_EQ(snapshot(*model, *learner), snapshot(*restored, *learner_b)) << c << ": state after the same updates";
    EXPECT_EQ(metrics_a, metrics_b) << c;

    // Without its state, the same model goes elsewhere.
    core::io::Reader again = parsed.section("model");
    auto fresh = core::read_model(again);
    auto learner_c = algorithm->make_rollout_learner(*fresh, p, kSeed);
    for (int i = kBefore; i < kBefore + kAfter; ++i) learner_c->learn(data[i], 1.0f - 0.1f * i, metrics);
    std::vector<float> wa, wc;
    model->get_weights(wa);
    fresh->get_weights(wc);
    EXPECT_NE(wa, wc) << c << ": the test can fail (the state matters)";

    expect_refusal_changes_nothing(*restored, *learner_b);
  } else {
    const auto data = batches(p, kBefore + kAfter, 5);
    auto learner = algorithm->make_transition_learner(*model, p, kSeed);
    core::Metrics metrics;
    std::vector<double> priorities;
    for (int i = 0; i < kBefore; ++i) learner->learn(data[i], 0.1f * i, priorities, metrics);
    const std::vector<std::uint8_t> file = snapshot(*model, *learner);
    std::vector<double> priorities_a;
    std::string metrics_a;
    for (int i = kBefore; i < kBefore + kAfter; ++i) {
      learner->learn(data[i], 0.1f * i, priorities, metrics);
      priorities_a.insert(priorities_a.end(), priorities.begin(), priorities.end());
      metrics_a += metrics_text(metrics);
    }

    const core::io::SnapshotFile parsed = core::io::SnapshotFile::parse(file, "memory", "learner");
    core::io::Reader model_in = parsed.section("model");
    auto restored = core::read_model(model_in);
    auto learner_b = algorithm->make_transition_learner(*restored, p, kSeed);
    core::io::Reader state_in = parsed.section("learner");
    learner_b->load_state(state_in);
    state_in.expect_end("the learner state");
    std::vector<double> priorities_b;
    std::string metrics_b;
    for (int i = kBefore; i < kBefore + kAfter; ++i) {
      learner_b->learn(data[i], 0.1f * i, priorities, metrics);
      priorities_b.insert(priorities_b.end(), priorities.begin(), priorities.end());
      metrics_b += metrics_text(metrics);
    }
    EXPECT_EQ(snapshot(*model, *learner), snapshot(*restored, *learner_b)) << c;
    EXPECT_EQ(priorities_a, priorities_b) << c;
    EXPECT_EQ(metrics_a, metrics_b) << c;

    core::io::Reader again = parsed.section("model");
    auto fresh = core::read_model(again);
    auto learner_c = algorithm->make_transition_learner(*fresh, p, kSeed);
    for (int i = kBefore; i < kBefore + kAfter; ++i) learner_c->learn(data[i], 0.1f * i, priorities, metrics);
    std::vector<float> wa, wc;
    model->get_weights(wa);
    fresh->get_weights(wc);
    EXPECT_NE(wa, wc) << c << ": the test can fail (the state matters)";

    expect_refusal_changes_nothing(*restored, *learner_b);
  }
}

// A state of one algorithm is never read by another.
TEST(LearnerStateErrors, AnotherAlgorithmsStateIsRefused) {
  core::ConfigNode root = core::ConfigNode::load_string("ppo: {}\na2c: {}\n", "t.yaml");
  const auto ppo = learner::find_algorithm("ppo").configure(root.child("ppo"));
  const auto a2c = learner::find_algorithm("a2c").configure(root.child("a2c"));
  auto env = envs::make_vector_env("CartPole-v1", 1);
  const learner::Problem p = small_problem(*env);
  auto model = ppo->make_model(p, 1);
  auto learner_ppo = ppo->make_rollout_learner(*model, p, 1);
  auto learner_a2c = a2c->make_rollout_learner(*model, p, 1);
  core::io::Writer w;
  learner_ppo->save_state(w);
  core::io::Reader r(w.bytes(), "x.snap", "learner");
  try {
    learner_a2c->load_state(r);
    FAIL() << "an a2c learner took a ppo state";
  } catch (const core::io::FormatError& e) {
    EXPECT_NE(e.reason().find("the state of a 'ppo' learner, not 'a2c'"), std::string::npos) << e.what();
  }
  // The same algorithm with another network: the optimizer sizes differ.
  learner::Problem wider = p;
  wider.network.hidden = {32, 32};
  auto big = ppo->make_model(wider, 1);
  auto learner_big = ppo->make_rollout_learner(*big, wider, 1);
  core::io::Reader r2(w.bytes());
  EXPECT_THROW(learner_big->load_state(r2), core::io::FormatError);
}

INSTANTIATE_TEST_SUITE_P(
    EveryAlgorithm, LearnerState,
    ::testing::Values(
        Case{"ppo_discrete", "CartPole-v1", "ppo", "{epochs: 2, minibatch_size: 32}"},
        Case{"ppo_continuous", "Pendulum-v1", "ppo", "{epochs: 2, minibatch_size: 32}"},
        Case{"ppo_vtrace", "CartPole-v1", "ppo", "{epochs: 2, minibatch_size: 32, vtrace: true}"},
        Case{"a2c_rmsprop_discrete", "CartPole-v1", "a2c", "{}"},
        Case{"a2c_rmsprop_continuous", "Pendulum-v1", "a2c", "{}"},
        Case{"a2c_adam_continuous", "Pendulum-v1", "a2c", "{optimizer: adam}"},
        Case{"trpo_discrete", "CartPole-v1", "trpo", "{critic_epochs: 2, critic_minibatch: 32}"},
        Case{"trpo_continuous", "Pendulum-v1", "trpo", "{critic_epochs: 2, critic_minibatch: 32}"},
        Case{"dqn_copy_target", "CartPole-v1", "dqn", "{target_update_every: 3, batch_size: 32}"},
        Case{"dqn_dueling_polyak", "Acrobot-v1", "dqn", "{target_update_every: 2, tau: 0.5, dueling: true, batch_size: 32}"},
        Case{"dqn_plain", "CartPole-v1", "dqn", "{double_q: false, target_update_every: 5, batch_size: 32}"},
        Case{"sac_auto_entropy", "Pendulum-v1", "sac", "{batch_size: 32, ent_coef: auto}"},
        Case{"sac_fixed_entropy", "MountainCarContinuous-v0", "sac", "{batch_size: 32, ent_coef: 0.1, target_update_every: 2}"},
        Case{"td3", "Pendulum-v1", "td3", "{batch_size: 32, policy_delay: 2}"},
        Case{"reinforce_discrete", "CartPole-v1", "reinforce", "{}"},
        Case{"reinforce_continuous", "Pendulum-v1", "reinforce", "{}"},
        Case{"imitation_discrete", "CartPole-v1", "imitation", "{expert: lqr, updates_per_round: 20, batch_size: 16}"},
        Case{"imitation_continuous", "Pendulum-v1", "imitation", "{expert: mpc, updates_per_round: 20, batch_size: 16}"}),
    [](const ::testing::TestParamInfo<Case>& info) { return info.param.name; });
