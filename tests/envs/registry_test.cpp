// The registry and environment options: ids, option parsing and the errors users see.
#include <gtest/gtest.h>

#include <string>

#include "envs/registry.hpp"

using namespace ddsrl::envs;

namespace {
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const EnvError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Registry, KnowsEveryEnvironment) {
  std::vector<std::string> ids;
  for (const EnvInfo& info : registered_envs()) ids.push_back(info.id);
  const std::vector<std::string> expected = {
      "CartPole-v1",        "Pendulum-v1",       "Acrobot-v1", "MountainCar-v0", "MountainCarContinuous-v0",
      "ReactionDiffusion-v0", "CartDoublePole-v0"};
  EXPECT_EQ(ids, expected);
  for (const std::string& id : ids) EXPECT_EQ(make_env(id)->spec().id, id);
}

TEST(Registry, UnknownIdListsTheValidOnes) {
  const std::string message = error_of([] { make_env("CartPole-v0"); });
  EXPECT_NE(message.find("unknown environment 'CartPole-v0'"), std::string::npos) << message;
  EXPECT_NE(message.find("CartPole-v1"), std::string::npos) << message;
  EXPECT_NE(message.find("ReactionDiffusion-v0"), std::string::npos) << message;
}

TEST(Registry, OutsideTextInMessagesIsCutAndHarmless) {
  // A 100 KB id, key or value (a --set from a script gone wrong) is not echoed whole, and a
  // terminal escape in one is not sent to the terminal.
  const std::string big(100000, 'x');
  for (const std::string& m : {error_of([&] { make_env(big); }),
                               error_of([&] { make_env("Pendulum-v1", EnvOptions::parse("", {"g=" + big})); }),
                               error_of([&] { make_env("Pendulum-v1", EnvOptions::parse("", {big + "=1"})); }),
                               error_of([&] { EnvOptions::parse(big, {"a=1", "a=2"}); })}) {
    EXPECT_LT(m.size(), 400u) << m.substr(0, 400);
    EXPECT_NE(m.find("... (100000 bytes)"), std::string::npos) << m;
  }
  const std::string m = error_of([] { make_env("Pendulum-v1", EnvOptions::parse("", {"g=\x1b[2J"})); });
  EXPECT_NE(m.find("g=?[2J"), std::string::npos) << m;
  EXPECT_NE(error_of([] { make_env("ab\xff" "cd\xc3"); }).find("'ab?cd?'"), std::string::npos)
      << "no byte of invalid UTF-8 reaches the message";
  EXPECT_EQ(m.find('\x1b'), std::string::npos) << m;
  EXPECT_NE(error_of([] { make_env("Pendulum-v1", EnvOptions::parse("", {"g=-1"})); }).find("g=-1: out of range"),
            std::string::npos)
      << "short values are shown as they are";
}

TEST(Registry, OptionErrorsNameTheEnvironmentKeyAndValue) {
  std::string m = error_of([] { make_env("ReactionDiffusion-v0", EnvOptions::parse("", {"n=abc"})); });
  EXPECT_NE(m.find("ReactionDiffusion-v0"), std::string::npos) << m;
  EXPECT_NE(m.find("n=abc"), std::string::npos) << m;
  m = error_of([] { make_env("ReactionDiffusion-v0", EnvOptions::parse("", {"lamda=3"})); });
  EXPECT_NE(m.find("unknown option 'lamda'"), std::string::npos) << m;
  EXPECT_NE(m.find("lambda"), std::string::npos) << m;  // the valid keys are listed
  m = error_of([] { make_env("CartPole-v1", EnvOptions::parse("", {"g=3"})); });
  EXPECT_NE(m.find("takes no options"), std::string::npos) << m;
  m = error_of([] { make_env("Pendulum-v1", EnvOptions::parse("", {"g=-1"})); });
  EXPECT_NE(m.find("out of range"), std::string::npos) << m;
  m = error_of([] { EnvOptions::parse("x", {"novalue"}); });
  EXPECT_NE(m.find("key=value"), std::string::npos) << m;
  m = error_of([] { EnvOptions::parse("x", {"a=1", "a=2"}); });
  EXPECT_NE(m.find("twice"), std::string::npos) << m;
}

TEST(Registry, OptionsChangeTheEnvironment) {
  auto pendulum = make_env("Pendulum-v1", EnvOptions::parse("", {"g=9.81"}));
  auto rd = make_env("ReactionDiffusion-v0", EnvOptions::parse("", {"n=128", "sensors=4", "actuators=2"}));
  EXPECT_EQ(rd->state().size(), 128u);
  EXPECT_EQ(rd->spec().observation_space.flat_size(), 4);
  EXPECT_EQ(rd->spec().action_space.flat_size(), 2);
  EXPECT_EQ(pendulum->spec().id, "Pendulum-v1");
}
