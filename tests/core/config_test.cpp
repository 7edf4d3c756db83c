// Strict YAML configs: errors name the file, the key and the line.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>

#include "core/config.hpp"

using ddsrl::core::ConfigError;
using ddsrl::core::ConfigNode;

namespace {
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}
const char* kText =
    "env: CartPole-v1\n"
    "seed: 3\n"
    "ppo:\n"
    "  epochs: ten\n"
    "  gamma: 0.99\n"
    "  hidden: [64, 64]\n";
}  // namespace

TEST(Config, ReadsTypedValuesWithDefaults) {
  ConfigNode root = ConfigNode::load_string(kText, "x.yaml");
  EXPECT_EQ(root.required_text("env"), "CartPole-v1");
  EXPECT_EQ(root.integer("seed", 0, 0, 100), 3);
  EXPECT_EQ(root.integer("envs", 8, 1, 100), 8);
  ConfigNode& ppo = root.child("ppo");
  EXPECT_DOUBLE_EQ(ppo.number("gamma", 0, 0, 1), 0.99);
  EXPECT_EQ(ppo.integers("hidden", {}, 1, 1000), (std::vector<long>{64, 64}));
}

TEST(Config, WrongTypeNamesFileLineAndKey) {
  ConfigNode root = ConfigNode::load_string(kText, "x.yaml");
  ConfigNode& ppo = root.child("ppo");
  const std::string m = error_of([&] { ppo.integer("epochs", 1, 1, 100); });
  EXPECT_EQ(m, "x.yaml:4: ppo.epochs: expected an integer");
}

TEST(Config, OutOfRangeAndUnknownKeys) {
  ConfigNode root = ConfigNode::load_string(kText, "x.yaml");
  EXPECT_NE(error_of([&] { root.integer("seed", 0, 5, 10); }).find("x.yaml:2: seed: 3 is out of range"), std::string::npos);
  root.required_text("env");
  ConfigNode& ppo = root.child("ppo");
  ppo.number("gamma", 0, 0, 1);
  ppo.integers("hidden", {}, 1, 1000);
  const std::string m = error_of([&] { root.expect_all_used(); });
  // seed was read above; ppo.epochs never was.
  EXPECT_NE(m.find("x.yaml:4: ppo.epochs: unknown key"), std::string::npos) << m;
  EXPECT_NE(m.find("gamma"), std::string::npos) << m;
}

TEST(Config, OverridesSetNestedKeysWithTypes) {
  ConfigNode root = ConfigNode::load_string(kText, "x.yaml");
  root.apply_overrides({"ppo.epochs=4", "stop.env_steps=5000", "env=Pendulum-v1"});
  EXPECT_EQ(root.child("ppo").integer("epochs", 1, 1, 100), 4);
  EXPECT_EQ(root.child("stop").integer("env_steps", 1, 1, 1000000), 5000);
  EXPECT_EQ(root.required_text("env"), "Pendulum-v1");
  EXPECT_NE(error_of([&] { root.apply_overrides({"nonsense"}); }).find("key=value"), std::string::npos);
}

TEST(Config, OverridesAreReadAsTheSameLineOfAFileWouldBe) {
  ConfigNode root = ConfigNode::load_string(kText, "x.yaml");
  // Text after a flow value is an error in a file ("hidden: [8] garbage"), so it is one here:
  // yaml-cpp alone would read the first value and drop the rest.
  EXPECT_EQ(error_of([&] { root.apply_overrides({"policy.hidden=[8] garbage"}); }),
            "--set policy.hidden: text after the value in '[8] garbage' (quote it if it is one string)");
  EXPECT_NE(error_of([&] { root.apply_overrides({"policy.hidden=[8"}); }).find("--set policy.hidden=[8: "),
            std::string::npos);
  // Every part of a dotted key is a name: "seed." is a typo, not "seed".
  for (const char* item : {"seed.=5", ".seed=5", "ppo..epochs=4"}) {
    EXPECT_NE(error_of([&] { root.apply_overrides({item}); }).find("an empty name in the dotted key"), std::string::npos)
        << item;
  }
  // A quoted string keeps its spaces; a flow mapping is still one value.
  root.apply_overrides({"env='Pendulum-v1'", "ppo={epochs: 3, gamma: 0.9}"});
  EXPECT_EQ(root.required_text("env"), "Pendulum-v1");
  EXPECT_EQ(root.child("ppo").integer("epochs", 1, 1, 100), 3);
  // A hostile value of 100k bytes is quoted by its start only, wherever it is reported.
  const std::string huge(100000, 'x');
  ConfigNode big = ConfigNode::load_string(kText, "x.yaml");
  big.apply_overrides({"seed=" + huge});
  const std::string m = error_of([&] { big.integer("seed", 1, 0, 9); });
  EXPECT_LT(m.size(), 300u) << m.substr(0, 300);
  EXPECT_NE(m.find("(100005 bytes)"), std::string::npos) << m;
  EXPECT_LT(error_of([&] { big.apply_overrides({"seed=[" + huge}); }).size(), 400u);
}

TEST(Config, ErrorsInOverridesNameTheOverrideNotALineOfTheFile) {
  // A --set value is parsed from its own one-line text: its marks are of that text, and
  // "x.yaml:1" would point a user at the wrong place.
  ConfigNode root = ConfigNode::load_string(kText, "x.yaml");
  root.apply_overrides({"ppo.epochs=many", "stop={env_steps: -3}", "policy.hiden=[8]"});
  EXPECT_EQ(error_of([&] { root.child("ppo").integer("epochs", 1, 1, 100); }),
            "x.yaml (--set ppo.epochs=many): ppo.epochs: expected an integer");
  EXPECT_EQ(error_of([&] { root.child("stop").integer("env_steps", 1, 1, 100); }),
            "x.yaml (--set stop={env_steps: -3}): stop.env_steps: -3 is out of range [1, 100]");
  EXPECT_EQ(root.overridden(), (std::vector<std::string>{"ppo.epochs", "stop", "policy.hiden"}));
  ConfigNode typo = ConfigNode::load_string("seed: 3\n", "x.yaml");
  typo.apply_overrides({"policy.hiden=[8]"});
  typo.integer("seed", 1, 0, 9);
  typo.child("policy").integers("hidden", {}, 1, 10);
  const std::string unknown = error_of([&] { typo.expect_all_used(); });
  EXPECT_EQ(unknown, "x.yaml (--set policy.hiden=[8]): policy.hiden: unknown key (valid here: hidden)");
  // The mappings a deep override makes on its way are its too.
  ConfigNode deep = ConfigNode::load_string("seed: 3\n", "x.yaml");
  deep.apply_overrides({"a.b.c=1"});
  deep.integer("seed", 1, 0, 9);
  EXPECT_EQ(error_of([&] { deep.expect_all_used(); }).rfind("x.yaml (--set a.b.c=1): a: unknown key", 0), 0u);
  // Keys the overrides did not touch keep their file lines.
  ConfigNode file_only = ConfigNode::load_string(kText, "x.yaml");
  file_only.apply_overrides({"ppo.gamma=0.9"});
  EXPECT_EQ(error_of([&] { file_only.child("ppo").integer("epochs", 1, 1, 2); }).rfind("x.yaml:", 0), 0u);
}

TEST(Config, MalformedYamlAndMissingKeys) {
  EXPECT_NE(error_of([] { ConfigNode::load_string("a: [1, 2\n", "bad.yaml"); }).find("bad.yaml:"), std::string::npos);
  EXPECT_NE(error_of([] { ConfigNode::load_string("- 1\n- 2\n", "list.yaml"); }).find("mapping"), std::string::npos);
  ConfigNode root = ConfigNode::load_string("seed: 1\n", "m.yaml");
  EXPECT_EQ(error_of([&] { root.required_text("env"); }), "m.yaml: env: required");
  EXPECT_NE(error_of([] { ConfigNode::load_file("/no/such/file.yaml"); }).find("cannot be read"), std::string::npos);
}

TEST(Config, KeysGivenTwiceAreErrors) {
  EXPECT_EQ(error_of([] { ConfigNode::load_string("seed: 1\nenv: a\nseed: 2\n", "d.yaml"); }),
            "d.yaml:3: seed: given twice (also on line 1)");
  EXPECT_EQ(error_of([] { ConfigNode::load_string("ppo:\n  epochs: 1\n  gamma: 0.9\n  epochs: 2\n", "d.yaml"); }),
            "d.yaml:4: ppo.epochs: given twice (also on line 2)");
  // Equal keys in different mappings are fine.
  EXPECT_EQ(error_of([] { ConfigNode::load_string("a:\n  n: 1\nb:\n  n: 1\n", "d.yaml"); }), "");
}

// Hostile or broken configs fail with a message naming the file, never with an exhausted
// stack or memory.
TEST(Config, HostileConfigsAreBounded) {
  const auto error = [](const std::string& text) {
    try {
      ddsrl::core::ConfigNode::load_string(text, "h.yaml");
    } catch (const ddsrl::core::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error("a: " + std::string(200000, '[') + std::string(200000, ']') + "\n").find("nested deeper"),
            std::string::npos);
  EXPECT_NE(error("a: 1\n" + std::string(2u << 20, '#') + "\n").find("larger than 1 MiB"), std::string::npos);
  // A file is read up to one byte past the limit: a large one is refused, one at the limit read whole.
  const std::string path = ::testing::TempDir() + "ddsrl-config-test-" + std::to_string(::getpid()) + ".yaml";
  const auto file_error = [&](std::size_t bytes) {
    std::ofstream(path, std::ios::trunc) << "a: 1\n" << std::string(bytes - 6, '#') << "\n";
    std::string e = error_of([&] { ConfigNode::load_file(path); });
    std::remove(path.c_str());
    return e;
  };
  EXPECT_NE(file_error(3u << 20).find("larger than 1 MiB"), std::string::npos);
  EXPECT_NE(file_error((1u << 20) + 1).find("larger than 1 MiB"), std::string::npos);
  EXPECT_EQ(file_error(1u << 20), "");
  std::string many = "a: [";
  for (int i = 0; i < 150000; ++i) many += "1,";
  EXPECT_NE(error(many + "1]\n").find("more than 100000"), std::string::npos);
  EXPECT_NE(error("? [1, 2]\n: 3\n").find("plain value"), std::string::npos);
  // A list with millions of entries is refused by the reader that asks for it.
  ddsrl::core::ConfigNode c = ddsrl::core::ConfigNode::load_string("hidden: [64, 64, 64]\n", "h.yaml");
  EXPECT_THROW(c.integers("hidden", {}, 1, 100, 2), ddsrl::core::ConfigError);
}
