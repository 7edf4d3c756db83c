// Learner snapshots (learner/learner_snapshot.hpp): a trained learner's snapshot decodes into a
// model and learner whose next updates are bit-identical to the original's, with its counters;
// a snapshot of another config or algorithm, or with hostile counters, is refused naming the
// section and field; in a SnapshotStore, a corrupt newest snapshot or one torn by a crash
// mid-write (the test hook) leaves the previous one to load.
#include <gtest/gtest.h>

#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <random>

#include "core/config.hpp"
#include "core/io/atomic_file.hpp"
#include "core/io/snapshot_store.hpp"
#include "learner/algorithm.hpp"
#include "learner/learner_snapshot.hpp"

using namespace ddsrl;
namespace fs = std::filesystem;

namespace {

learner::Problem cartpole(std::vector<int> hidden = {16, 16}) {
  learner::Problem p;
  p.network.obs_dim = 4;
  p.network.discrete = true;
  p.network.action_dim = 2;
  p.network.hidden = std::move(hidden);
  p.obs_low = {-4.8f, -5.0f, -0.42f, -5.0f};
  p.obs_high = {4.8f, 5.0f, 0.42f, 5.0f};
  p.total_env_steps = 10000;
  return p;
}

std::shared_ptr<const learner::Algorithm> algorithm(const std::string& name) {
  core::ConfigNode root = core::ConfigNode::load_string(name + ": {}\n", "test.yaml");
  return learner::find_algorithm(name).configure(root.child(name));
}

core::TransitionBatch batch(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  core::TransitionBatch b;
  const int n = 32;
  b.obs.resize(4, n);
  b.next_obs.resize(4, n);
  b.action.resize(1, n);
  b.reward.resize(n);
  b.discount.resize(n);
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < 4; ++i) {
      b.obs(i, j) = normal(rng);
      b.next_obs(i, j) = normal(rng);
    }
    b.action(0, j) = static_cast<float>(j % 2);
    b.reward[j] = 1.0f;
    b.discount[j] = 0.99f;
    b.keys.push_back(static_cast<core::Key>(j + 1));
    b.probabilities.push_back(0.01);
  }
  b.table_size = 1000;
  return b;
}

struct Trained {
  std::unique_ptr<core::Model> model;
  std::unique_ptr<learner::TransitionLearner> learner;
  learner::LearnerProgress progress;
};

Trained trained_dqn(const learner::Algorithm& a, const learner::Problem& p, int updates) {
  Trained t;
  t.model = a.make_model(p, 3);
  t.learner = a.make_transition_learner(*t.model, p, 3);
  core::Metrics m;
  std::vector<double> priorities;
  for (int i = 0; i < updates; ++i) t.learner->learn(batch(static_cast<std::uint64_t>(i)), 0.1f, priorities, m);
  t.progress.epoch = 2;
  t.progress.version = 41;
  t.progress.updates = static_cast<std::uint64_t>(updates);
  t.progress.consumed_steps = 1234;
  t.progress.returns.count = 17;
  t.progress.returns.mean[0] = 3.5;
  t.progress.returns.var[0] = 0.25;
  return t;
}

std::vector<float> weights(const core::Model& m) {
  std::vector<float> w;
  m.get_weights(w);
  return w;
}

fs::path fresh_folder(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("ddsrl-learner-snapshot-" + name + "-" + std::to_string(getpid()));
  fs::remove_all(dir);
  return dir;
}

}  // namespace

TEST(LearnerSnapshot, RestoresModelLearnerAndCounters) {
  const auto a = algorithm("dqn");
  const learner::Problem p = cartpole();
  Trained t = trained_dqn(*a, p, 5);
  const auto bytes = learner::encode_learner_snapshot(t.progress, *t.model, nullptr, t.learner.get());
  const auto file = core::io::SnapshotFile::parse(bytes, "memory", learner::kLearnerSnapshotKind);
  learner::RestoredLearner r = learner::decode_learner_snapshot(file, *a, p, 3);
  EXPECT_EQ(r.progress.epoch, 2u);
  EXPECT_EQ(r.progress.version, 41u);
  EXPECT_EQ(r.progress.updates, 5u);
  EXPECT_EQ(r.progress.consumed_steps, 1234u);
  EXPECT_EQ(r.progress.returns.count, 17);
  EXPECT_EQ(r.progress.returns.mean[0], 3.5);
  EXPECT_EQ(r.progress.returns.var[0], 0.25);
  ASSERT_TRUE(r.transition);
  EXPECT_FALSE(r.rollout);
  EXPECT_EQ(weights(*r.model), weights(*t.model));
  // The next updates are the same, to the bit.
  core::Metrics m;
  std::vector<double> pa, pb;
  for (int i = 10; i < 13; ++i) {
    t.learner->learn(batch(static_cast<std::uint64_t>(i)), 0.2f, pa, m);
    r.transition->learn(batch(static_cast<std::uint64_t>(i)), 0.2f, pb, m);
    EXPECT_EQ(pa, pb);
  }
  EXPECT_EQ(weights(*r.model), weights(*t.model));
}

TEST(LearnerSnapshot, RolloutLearnersToo) {
  const auto a = algorithm("ppo");
  const learner::Problem p = cartpole();
  auto model = a->make_model(p, 3);
  auto learner = a->make_rollout_learner(*model, p, 3);
  learner::LearnerProgress progress;
  progress.version = 7;
  const auto bytes = learner::encode_learner_snapshot(progress, *model, learner.get(), nullptr);
  const auto file = core::io::SnapshotFile::parse(bytes, "memory", learner::kLearnerSnapshotKind);
  learner::RestoredLearner r = learner::decode_learner_snapshot(file, *a, p, 3);
  EXPECT_TRUE(r.rollout);
  EXPECT_EQ(r.progress.version, 7u);
  EXPECT_EQ(weights(*r.model), weights(*model));
  EXPECT_THROW(learner::encode_learner_snapshot(progress, *model, nullptr, nullptr), std::invalid_argument);
}

TEST(LearnerSnapshot, AnotherConfigOrAlgorithmIsRefusedNamingBoth) {
  const auto dqn = algorithm("dqn");
  Trained t = trained_dqn(*dqn, cartpole({16, 16}), 2);
  const auto bytes = learner::encode_learner_snapshot(t.progress, *t.model, nullptr, t.learner.get());
  const auto file = core::io::SnapshotFile::parse(bytes, "snap", learner::kLearnerSnapshotKind);
  try {
    learner::decode_learner_snapshot(file, *dqn, cartpole({32, 32}), 3);
    FAIL() << "another network's snapshot was taken";
  } catch (const core::io::FormatError& e) {
    EXPECT_EQ(e.section(), "model");
    EXPECT_NE(e.reason().find("4-16-16-2"), std::string::npos) << e.what();
    EXPECT_NE(e.reason().find("4-32-32-2"), std::string::npos) << e.what();
  }
  // A ppo run cannot continue from a dqn learner (the model kind differs first).
  EXPECT_THROW(learner::decode_learner_snapshot(file, *algorithm("ppo"), cartpole(), 3), core::io::FormatError);
}

TEST(LearnerSnapshot, HostileProgressIsRefusedNamingTheField) {
  const auto a = algorithm("dqn");
  const learner::Problem p = cartpole();
  Trained t = trained_dqn(*a, p, 1);
  // Builds a snapshot whose progress section is `progress` (the other sections are sound).
  const auto with_progress = [&](const std::function<void(core::io::Writer&)>& progress) {
    core::io::SnapshotBuilder b(learner::kLearnerSnapshotKind);
    progress(b.section("progress"));
    core::write_model(b.section("model"), *t.model);
    t.learner->save_state(b.section("learner"));
    return core::io::SnapshotFile::parse(b.finish(), "hostile", learner::kLearnerSnapshotKind);
  };
  const auto refused = [&](const std::function<void(core::io::Writer&)>& progress, const std::string& field) {
    try {
      learner::decode_learner_snapshot(with_progress(progress), *a, p, 3);
      ADD_FAILURE() << "taken; expected a complaint about " << field;
    } catch (const core::io::FormatError& e) {
      EXPECT_EQ(e.section(), "progress");
      EXPECT_NE(e.reason().find(field), std::string::npos) << e.what();
    }
  };
  const auto good = [](core::io::Writer& w, std::uint32_t version, std::uint32_t epoch, std::uint64_t v, double count,
                       double mean, double var) {
    w.u32(version);
    w.u32(epoch);
    w.u64(v);
    w.u64(1);
    w.u64(0);
    w.f64(count);
    w.doubles(std::vector<double>{mean});
    w.doubles(std::vector<double>{var});
  };
  refused([&](core::io::Writer& w) { good(w, 2, 0, 0, 1, 0, 1); }, "progress version");
  refused([&](core::io::Writer& w) { good(w, 1, 0x80000000u, 0, 1, 0, 1); }, "epoch");
  refused([&](core::io::Writer& w) { good(w, 1, 0, std::uint64_t(1) << 60, 1, 0, 1); }, "version");
  refused([&](core::io::Writer& w) { good(w, 1, 0, 0, NAN, 0, 1); }, "returns count");
  refused([&](core::io::Writer& w) { good(w, 1, 0, 0, -1, 0, 1); }, "returns count");
  refused([&](core::io::Writer& w) { good(w, 1, 0, 0, 1, 0, -2); }, "returns moments");
  refused([&](core::io::Writer& w) { good(w, 1, 0, 0, 1, INFINITY, 1); }, "returns moments");
  refused([&](core::io::Writer& w) {
    good(w, 1, 0, 0, 1, 0, 1);
    w.u8(0);
  }, "progress section");
  refused([&](core::io::Writer& w) { w.u32(1); w.u32(0); }, "version");  // truncated
  refused([&](core::io::Writer& w) {  // a count of 2^40 means
    w.u32(1); w.u32(0); w.u64(0); w.u64(0); w.u64(0); w.f64(1); w.u64(std::uint64_t(1) << 40);
  }, "returns mean");
  learner::decode_learner_snapshot(with_progress([&](core::io::Writer& w) { good(w, 1, 3, 9, 1, 0, 1); }), *a, p, 3);
}

// In the store: a newest snapshot with a flipped byte is passed over (and said why), the
// previous one restores.
TEST(LearnerSnapshot, CorruptNewestFallsBackToThePrevious) {
  const auto a = algorithm("dqn");
  const learner::Problem p = cartpole();
  const fs::path dir = fresh_folder("corrupt");
  core::io::SnapshotStore store(dir, "learner");
  Trained t = trained_dqn(*a, p, 2);
  store.write(learner::encode_learner_snapshot(t.progress, *t.model, nullptr, t.learner.get()));
  t.progress.version = 99;
  const fs::path newest = store.write(learner::encode_learner_snapshot(t.progress, *t.model, nullptr, t.learner.get()));
  std::vector<std::uint8_t> bytes = core::io::read_file(newest);
  bytes[bytes.size() / 2] ^= 0x10;  // in the model or the learner state
  core::io::write_file_atomic(newest, bytes);
  std::optional<learner::RestoredLearner> r;
  const auto loaded = store.load_newest(learner::kLearnerSnapshotKind, [&](const core::io::SnapshotFile& f) {
    r = learner::decode_learner_snapshot(f, *a, p, 3);
  });
  ASSERT_TRUE(loaded.has_value());
  ASSERT_EQ(loaded->skipped.size(), 1u);
  EXPECT_NE(loaded->skipped[0].file.find(newest.filename().string()), std::string::npos);
  EXPECT_FALSE(loaded->skipped[0].section.empty()) << loaded->skipped[0].reason;
  EXPECT_NE(loaded->skipped[0].reason.find("checksum"), std::string::npos) << loaded->skipped[0].reason;
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->progress.version, 41u) << "the previous snapshot";
  fs::remove_all(dir);
}

// A learner killed while writing its snapshot (the test hook aborts halfway): the previous
// snapshot restores.
TEST(LearnerSnapshotDeathTest, CrashMidWriteRestoresThePrevious) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const auto a = algorithm("dqn");
  const learner::Problem p = cartpole();
  const fs::path dir = fresh_folder("crash");
  Trained t = trained_dqn(*a, p, 2);
  {
    core::io::SnapshotStore store(dir, "learner");
    store.write(learner::encode_learner_snapshot(t.progress, *t.model, nullptr, t.learner.get()));
  }
  t.progress.version = 77;
  const auto second = learner::encode_learner_snapshot(t.progress, *t.model, nullptr, t.learner.get());
  EXPECT_DEATH(
      {
        ::setenv("DDSRL_TEST_CRASH_SNAPSHOT", (std::to_string(second.size() / 2) + ":learner-").c_str(), 1);
        core::io::SnapshotStore store(dir, "learner");
        store.write(second);
      },
      "DDSRL_TEST_CRASH_SNAPSHOT: abort after");
  core::io::SnapshotStore store(dir, "learner");
  std::optional<learner::RestoredLearner> r;
  const auto loaded = store.load_newest(learner::kLearnerSnapshotKind, [&](const core::io::SnapshotFile& f) {
    r = learner::decode_learner_snapshot(f, *a, p, 3);
  });
  ASSERT_TRUE(loaded.has_value());
  EXPECT_EQ(loaded->sequence, 1u);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->progress.version, 41u);
  EXPECT_EQ(weights(*r->model), weights(*t.model));
  fs::remove_all(dir);
  // The death test's child ran this test from its start in a process of its own (the
  // "threadsafe" style) and made its own folder, named by its pid, before it aborted.
  for (const auto& e : fs::directory_iterator(fs::temp_directory_path())) {
    const std::string name = e.path().filename().string(), prefix = "ddsrl-learner-snapshot-crash-";
    if (name.rfind(prefix, 0) != 0) continue;
    const pid_t pid = static_cast<pid_t>(std::atol(name.c_str() + prefix.size()));
    if (pid > 0 && ::kill(pid, 0) != 0 && errno == ESRCH) fs::remove_all(e.path());
  }
}
