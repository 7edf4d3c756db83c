// Construction options of an environment, given as text key=value pairs (from a command line
// or a config file) and read back typed, with range checks.
//
// Every getter records the key as known, so expect_all_used() can reject a misspelt option and
// list the valid ones. All errors are EnvError naming the environment, the key and the value.
// Not thread-safe.
#pragma once

#include <initializer_list>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace ddsrl::envs {

// Outside text (an id, an option's key or value) as envs' messages show it: control characters
// and non-ASCII bytes as '?', cut after 64 bytes with its size; core::quoted's rule, which envs (depending on nothing
// of ours) cannot call.
std::string shown(std::string text);

class EnvOptions {
 public:
  EnvOptions() = default;
  // `context` prefixes every error ("ReactionDiffusion-v0"); shown() is applied to it.
  EnvOptions(std::string context, std::map<std::string, std::string> values);
  // Parses "key=value" items; throws EnvError on an item without '=' or a repeated key.
  static EnvOptions parse(std::string context, const std::vector<std::string>& items);

  void set_context(std::string context) { context_ = std::move(context); }

  // The value of `key` as a number in [min, max], or `fallback` when absent.
  double number(const std::string& key, double fallback, double min, double max);
  int integer(const std::string& key, int fallback, int min, int max);
  bool flag(const std::string& key, bool fallback);
  // One of `choices`, or `fallback` when absent.
  std::string choice(const std::string& key, const std::string& fallback,
                     std::initializer_list<const char*> choices);

  // Throws EnvError if a given key was never asked for, listing those that were.
  void expect_all_used() const;

  bool empty() const { return values_.empty(); }
  const std::map<std::string, std::string>& values() const { return values_; }

 private:
  const std::string* find(const std::string& key);
  [[noreturn]] void fail(const std::string& key, const std::string& value,
                         const std::string& why) const;

  std::string context_;
  std::map<std::string, std::string> values_;
  std::set<std::string> known_;
};

}  // namespace ddsrl::envs
