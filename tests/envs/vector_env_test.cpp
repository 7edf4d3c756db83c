// VectorEnv: auto-reset, final observations, seeding, and no allocation in step().
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <set>
#include <vector>

#include "envs/registry.hpp"

// Counts every heap allocation in this test binary, so a test can assert that none happen.
namespace {
std::atomic<long> g_allocations{0};
}
void* operator new(std::size_t size) {
  ++g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

using namespace ddsrl::envs;

TEST(VectorEnv, AutoResetKeepsTheFinalObservationAndHowTheEpisodeEnded) {
  auto venv = make_vector_env("CartPole-v1", 8);
  venv->reset(5);
  std::vector<std::int32_t> actions(8, 1);  // always push right: episodes end fast
  int terminated = 0;
  for (int t = 0; t < 200; ++t) {
    // What each env's state will be after the step is unknown before it; check after.
    venv->step(actions);
    for (int i = 0; i < 8; ++i) {
      if (!venv->done(i)) continue;
      ++terminated;
      EXPECT_TRUE(venv->terminated()[i]);
      EXPECT_FALSE(venv->truncated()[i]);
      // The final observation is past the termination bound; the new one is a fresh start.
      const float final_x = venv->final_obs()[i * 4], final_theta = venv->final_obs()[i * 4 + 2];
      EXPECT_TRUE(std::abs(final_x) > 2.4f || std::abs(final_theta) > 0.2094f);
      for (int d = 0; d < 4; ++d) EXPECT_LE(std::abs(venv->obs()[i * 4 + d]), 0.05f);
      EXPECT_EQ(venv->env(i).elapsed_steps(), 0);
      EXPECT_EQ(venv->episode_return()[i], venv->episode_length()[i]);  // +1 per step
    }
  }
  EXPECT_GT(terminated, 8);
}

TEST(VectorEnv, TruncationIsDistinguishableFromTermination) {
  auto venv = make_vector_env("Pendulum-v1", 3);
  venv->reset(0);
  std::vector<float> actions(3, 0.0f);
  for (int t = 1; t <= 200; ++t) {
    venv->step(std::span<const float>(actions));
    for (int i = 0; i < 3; ++i) {
      EXPECT_FALSE(venv->terminated()[i]);
      EXPECT_EQ(venv->truncated()[i] != 0, t == 200);
    }
  }
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(venv->episode_length()[i], 200);
    // The final observation is the 200th step's, not the reset's.
    EXPECT_NE(venv->final_obs()[i * 3 + 2], venv->obs()[i * 3 + 2]);
  }
}

TEST(VectorEnv, SeedingIsReproducibleAndEnvsDiffer) {
  auto a = make_vector_env("Acrobot-v1", 4), b = make_vector_env("Acrobot-v1", 4);
  a->reset(11);
  b->reset(11);
  EXPECT_TRUE(std::equal(a->obs().begin(), a->obs().end(), b->obs().begin()));
  std::set<float> first;
  for (int i = 0; i < 4; ++i) first.insert(a->obs()[i * 6 + 4]);
  EXPECT_EQ(first.size(), 4u);
  std::vector<std::int32_t> actions = {0, 1, 2, 1};
  for (int t = 0; t < 600; ++t) {
    a->step(actions);
    b->step(actions);
  }
  EXPECT_TRUE(std::equal(a->obs().begin(), a->obs().end(), b->obs().begin()));
  b->reset(12);
  EXPECT_FALSE(std::equal(a->obs().begin(), a->obs().end(), b->obs().begin()));
}

TEST(VectorEnv, WrongActionsAreErrors) {
  auto discrete = make_vector_env("CartPole-v1", 2);
  discrete->reset(0);
  std::vector<std::int32_t> three(3, 0), bad = {0, 2};
  std::vector<float> floats(2, 0.0f);
  EXPECT_THROW(discrete->step(three), EnvError);
  EXPECT_THROW(discrete->step(bad), EnvError);
  EXPECT_THROW(discrete->step(std::span<const float>(floats)), EnvError);
  auto box = make_vector_env("ReactionDiffusion-v0", 2);
  box->reset(0);
  std::vector<float> short_actions(15, 0.0f);
  EXPECT_THROW(box->step(std::span<const float>(short_actions)), EnvError);
  std::vector<std::int32_t> ints(2, 0);
  EXPECT_THROW(box->step(ints), EnvError);
  EXPECT_THROW(make_vector_env("CartPole-v1", 0), EnvError);
}

TEST(VectorEnv, StepAllocatesNothing) {
  for (const EnvInfo& info : registered_envs()) {
    auto venv = make_vector_env(info.id, 16);
    venv->reset(1);
    const Space& space = venv->spec().action_space;
    std::vector<std::int32_t> discrete(16, 0);
    std::vector<float> continuous(16 * static_cast<std::size_t>(space.flat_size()), 0.25f);
    // Warm up: some solvers allocate their workspace on first use.
    for (int t = 0; t < 5; ++t) {
      space.is_discrete() ? venv->step(discrete) : venv->step(std::span<const float>(continuous));
    }
    const long before = g_allocations.load();
    for (int t = 0; t < 1500; ++t) {  // long enough to cross episode ends and auto-resets
      for (auto& a : discrete) a = (a + 1) % std::max(1, space.n);
      space.is_discrete() ? venv->step(discrete) : venv->step(std::span<const float>(continuous));
    }
    EXPECT_EQ(g_allocations.load() - before, 0) << info.id;
  }
}

TEST(VectorEnv, RestartEndsOneEnvsEpisodeAlone) {
  auto v = make_vector_env("Pendulum-v1", 2);
  v->reset(3);
  const std::vector<float> f(2, 0.5f);
  for (int t = 0; t < 5; ++t) v->step(std::span<const float>(f));
  const std::vector<double> other = v->env(1).state();
  const std::vector<float> before(v->obs().begin(), v->obs().begin() + 3);
  v->restart(0);
  EXPECT_EQ(v->env(0).elapsed_steps(), 0);
  EXPECT_EQ(v->env(1).elapsed_steps(), 5);
  EXPECT_EQ(v->env(1).state(), other) << "the other env is untouched";
  std::vector<float> observed(3);
  v->env(0).observe(observed);
  EXPECT_TRUE(std::equal(observed.begin(), observed.end(), v->obs().begin())) << "obs() holds the new first observation";
  EXPECT_FALSE(std::equal(before.begin(), before.end(), v->obs().begin()));
  // Its next episode counts from the restart: 200 steps to Pendulum's time limit.
  for (int t = 0; t < 195; ++t) v->step(std::span<const float>(f));
  EXPECT_TRUE(v->truncated()[1]);
  EXPECT_FALSE(v->truncated()[0]);
  for (int t = 0; t < 5; ++t) v->step(std::span<const float>(f));
  EXPECT_TRUE(v->truncated()[0]);
  EXPECT_EQ(v->episode_length()[0], 200);
  EXPECT_THROW(v->restart(2), EnvError);
  EXPECT_THROW(v->restart(-1), EnvError);
}
