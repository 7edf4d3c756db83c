// Reading YAML experiment configs strictly: every key is looked up by name with its type and
// range, and whatever was not looked up is an error; a duplicate key is an error, and a file
// is bounded (1 MiB, 32 levels, 100,000 values) before and after it is parsed. Every error names the file, the key's
// dotted path and its line, e.g. "deploy/configs/x.yaml:7: ppo.epochs: expected an integer".
//
// A ConfigNode is a view of one mapping; child() gives a nested one. Not thread-safe.
#pragma once

#include <yaml-cpp/yaml.h>

#include <deque>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace ddsrl::core {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class ConfigNode {
 public:
  // Parses `path`; throws ConfigError when it cannot be read or is not a YAML mapping.
  static ConfigNode load_file(const std::string& path);
  // Parses `text` as if it came from a file called `name`.
  static ConfigNode load_string(const std::string& text, const std::string& name);

  // Applies "dotted.key=value" overrides (from --set) before anything is read; the value is
  // parsed as YAML (so 3, 0.5, true, [64, 64] keep their types). Throws ConfigError on an
  // item without '='. Errors about an overridden key (or one inside an overridden mapping)
  // name the override, "--set ppo.epochs=x: ...", not a line of the file.
  void apply_overrides(const std::vector<std::string>& items);
  // The dotted keys given with --set so far (shared by the root and its children), in order.
  std::vector<std::string> overridden() const;

  bool has(const std::string& key) const;
  double number(const std::string& key, double fallback, double min, double max);
  long integer(const std::string& key, long fallback, long min, long max);
  bool flag(const std::string& key, bool fallback);
  std::string text(const std::string& key, const std::string& fallback);
  std::string choice(const std::string& key, const std::string& fallback, const std::vector<std::string>& choices);
  // At most `max_count` entries.
  std::vector<long> integers(const std::string& key, const std::vector<long>& fallback, long min, long max,
                             std::size_t max_count = 64);
  // A required string.
  std::string required_text(const std::string& key);
  // The nested mapping under `key` (an empty one when absent). The reference stays valid as
  // long as this node lives; its keys are checked by this node's expect_all_used().
  ConfigNode& child(const std::string& key);
  // Every key of a mapping child, as text: for free-form option maps (environment options).
  std::vector<std::pair<std::string, std::string>> string_map(const std::string& key);

  // Throws ConfigError for the first key of this mapping that was never asked for, listing
  // the known ones. Call on the root after reading everything; children are checked too.
  void expect_all_used() const;
  // The node as YAML text (after any overrides): what a run folder records as its config.
  std::string dump() const;

  const std::string& file() const { return *file_; }

 private:
  struct Override {
    std::string key;   // dotted
    std::string item;  // as given, key=value (its start only when long: it is quoted in errors)
  };
  ConfigNode(std::shared_ptr<const std::string> file, YAML::Node node, std::string prefix,
             std::shared_ptr<std::vector<Override>> overrides);
  YAML::Node lookup(const std::string& key);
  [[noreturn]] void fail(const std::string& key, const YAML::Node& at, const std::string& why) const;
  // "FILE:LINE" for `at`, or "--set ITEM" when the dotted key (prefix_ + key) was overridden.
  std::string where(const std::string& key, const YAML::Node& at) const;

  std::shared_ptr<const std::string> file_;
  std::shared_ptr<std::vector<Override>> overrides_;
  YAML::Node node_;
  std::string prefix_;
  std::set<std::string> known_;
  std::deque<ConfigNode> children_;  // deque: references to children stay valid
};

}  // namespace ddsrl::core
