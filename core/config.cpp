#include "core/config.hpp"

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string_view>

#include "core/quoted.hpp"

namespace ddsrl::core {

namespace {

// Bounds on what a config may be: hostile or broken files fail with a message, never with an
// exhausted stack or memory. yaml-cpp parses flow collections ([...], {...}) recursively, so
// their nesting is checked before it parses.
constexpr std::size_t kMaxConfigBytes = 1u << 20;
constexpr int kMaxDepth = 32;
constexpr std::size_t kMaxNodes = 100000;

void check_flow_nesting(const std::string& text, const std::string& name) {
  int depth = 0, line = 1;
  char quote = 0;
  bool comment = false;
  for (char c : text) {
    if (c == '\n') {
      ++line;
      comment = false;
      continue;
    }
    if (comment) continue;
    if (quote) {
      if (c == quote) quote = 0;
      continue;
    }
    if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '#') {
      comment = true;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxDepth) throw ConfigError(name + ":" + std::to_string(line) + ": nested deeper than " +
                                                 std::to_string(kMaxDepth) + " levels");
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
}

// Walks the parsed tree (iteratively): keys that are not scalars, nesting and size (then the
// recursive checks below may recurse).
void check_tree(const YAML::Node& root, const std::string& name) {
  std::vector<std::pair<YAML::Node, int>> todo = {{root, 0}};
  std::size_t nodes = 0;
  while (!todo.empty()) {
    auto [node, depth] = todo.back();
    todo.pop_back();
    if (++nodes > kMaxNodes) throw ConfigError(name + ": more than " + std::to_string(kMaxNodes) + " values");
    const auto at = [&](const YAML::Node& n) { return name + ":" + std::to_string(n.Mark().line + 1) + ": "; };
    if (depth > kMaxDepth) throw ConfigError(at(node) + "nested deeper than " + std::to_string(kMaxDepth) + " levels");
    if (node.IsMap()) {
      for (const auto& kv : node) {
        if (!kv.first.IsScalar()) throw ConfigError(at(kv.first) + "a key must be a plain value");
        todo.push_back({kv.second, depth + 1});
      }
    } else if (node.IsSequence()) {
      for (const YAML::Node& item : node) todo.push_back({item, depth + 1});
    }
  }
}

}  // namespace

ConfigNode::ConfigNode(std::shared_ptr<const std::string> file, YAML::Node node, std::string prefix,
                       std::shared_ptr<std::vector<Override>> overrides)
    : file_(std::move(file)), overrides_(std::move(overrides)), node_(std::move(node)), prefix_(std::move(prefix)) {}

namespace {

// yaml-cpp keeps one of two equal keys of a mapping silently; a config that says a key twice
// is an error naming both lines.
void reject_duplicate_keys(const YAML::Node& node, const std::string& name, const std::string& prefix) {
  if (node.IsSequence()) {
    for (const YAML::Node& item : node) reject_duplicate_keys(item, name, prefix);
    return;
  }
  if (!node.IsMap()) return;
  std::map<std::string, int> seen;
  for (const auto& kv : node) {
    const std::string key = kv.first.Scalar();
    const int line = kv.first.Mark().line + 1;
    const auto [it, fresh] = seen.emplace(key, line);
    if (!fresh) {
      throw ConfigError(name + ":" + std::to_string(line) + ": " + prefix + key + ": given twice (also on line " +
                        std::to_string(it->second) + ")");
    }
    reject_duplicate_keys(kv.second, name, prefix + key + ".");
  }
}

}  // namespace

ConfigNode ConfigNode::load_string(const std::string& text, const std::string& name) {
  auto file = std::make_shared<const std::string>(name);
  if (text.size() > kMaxConfigBytes) throw ConfigError(name + ": larger than 1 MiB: not a config");
  check_flow_nesting(text, name);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(name + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  check_tree(root, name);
  if (root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  if (!root.IsMap()) throw ConfigError(name + ": the config must be a YAML mapping of keys to values");
  reject_duplicate_keys(root, name, "");
  return ConfigNode(file, root, "", std::make_shared<std::vector<Override>>());
}

ConfigNode ConfigNode::load_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot be read");
  // At most one byte past the limit (load_string then refuses the file), read as it comes: a
  // buffer of the limit's size zeroed for every load made each config cost a 1 MiB memset
  // (fuzz_config ran at 100 inputs/s).
  std::string text;
  char block[1 << 14];
  while (text.size() <= kMaxConfigBytes && in.read(block, sizeof block).gcount() > 0) {
    text.append(block, static_cast<std::size_t>(in.gcount()));
  }
  if (text.size() > kMaxConfigBytes + 1) text.resize(kMaxConfigBytes + 1);
  return load_string(text, path);
}

void ConfigNode::apply_overrides(const std::vector<std::string>& items) {
  for (const std::string& item : items) {
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0) throw ConfigError("--set " + quoted(item) + ": expected key=value");
    const std::string key = item.substr(0, eq);
    const std::string name = "--set " + quoted(key);
    // Every part of the dotted key is a name: "seed." or "a..b" is a typo, not "seed" or "a.b".
    std::vector<std::string> path;
    for (std::size_t from = 0;;) {
      const std::size_t dot = key.find('.', from);
      path.push_back(key.substr(from, dot == std::string::npos ? std::string::npos : dot - from));
      if (path.back().empty()) throw ConfigError(name + ": an empty name in the dotted key");
      if (dot == std::string::npos) break;
      from = dot + 1;
    }
    const std::string text = item.substr(eq + 1);
    if (text.size() > kMaxConfigBytes) throw ConfigError(name + ": a value larger than 1 MiB");
    check_flow_nesting(text, name);
    // A one-line flow or quoted value is read as the same line of a file would be ("key:
    // TEXT"), so that text after it ("[8] garbage") is the error it is there, not silently
    // dropped; anything else as before, by itself (a plain scalar has no "after": "8 x" is one
    // string).
    const std::size_t first = text.find_first_not_of(' ');
    const bool flow = text.find_first_of("\r\n") == std::string::npos && first != std::string::npos &&
                      std::string_view("[{\"'").find(text[first]) != std::string_view::npos;
    YAML::Node value;
    try {
      if (flow) {
        const YAML::Node line = YAML::Load("v: " + text);
        if (!line.IsMap() || line.size() != 1 || !line["v"]) throw ConfigError(name + ": not one value: " + quoted(text));
        value = line["v"];
      } else {
        value = YAML::Load(text);
      }
    } catch (const YAML::Exception& e) {
      bool alone = false;  // the value parses by itself: what follows it is the fault
      try {
        alone = flow && (YAML::Load(text), true);
      } catch (const YAML::Exception&) {
      }
      if (alone) throw ConfigError(name + ": text after the value in '" + quoted(text) + "' (quote it if it is one string)");
      throw ConfigError("--set " + quoted(item) + ": " + e.msg);
    }
    check_tree(value, name);
    YAML::Node at = node_;
    for (std::size_t i = 0; i + 1 < path.size(); ++i) {
      if (!at[path[i]] || !at[path[i]].IsMap()) at[path[i]] = YAML::Node(YAML::NodeType::Map);
      at.reset(at[path[i]]);
    }
    at[path.back()] = value;
    overrides_->push_back({key, quoted(item)});
  }
}

std::vector<std::string> ConfigNode::overridden() const {
  std::vector<std::string> keys;
  for (const Override& o : *overrides_) keys.push_back(o.key);
  return keys;
}

std::string ConfigNode::where(const std::string& key, const YAML::Node& at) const {
  // The last override that set this key or a mapping around it is where its value came from
  // (a node parsed from a --set value has marks of that one-line text, not of the file).
  const std::string dotted = prefix_ + key;
  for (auto o = overrides_->rbegin(); o != overrides_->rend(); ++o) {
    // The key itself, one inside it (a mapping set), or one on its way (`--set a.b.c=1` made
    // the mappings a and a.b).
    if (dotted == o->key || dotted.rfind(o->key + ".", 0) == 0 || o->key.rfind(dotted + ".", 0) == 0) {
      return *file_ + " (--set " + o->item + ")";
    }
  }
  const YAML::Mark mark = at.Mark();
  return *file_ + (mark.line >= 0 ? ":" + std::to_string(mark.line + 1) : std::string(" (--set)"));
}

void ConfigNode::fail(const std::string& key, const YAML::Node& at, const std::string& why) const {
  throw ConfigError(where(key, at) + ": " + quoted(prefix_ + key) + ": " + why);
}

bool ConfigNode::has(const std::string& key) const { return static_cast<bool>(node_[key]); }

YAML::Node ConfigNode::lookup(const std::string& key) {
  known_.insert(key);
  return node_[key];
}

double ConfigNode::number(const std::string& key, double fallback, double min, double max) {
  const YAML::Node n = lookup(key);
  if (!n) return fallback;
  double v = 0;
  if (!n.IsScalar() || !YAML::convert<double>::decode(n, v) || !std::isfinite(v)) {
    fail(key, n, "expected a number");
  }
  if (v < min || v > max) {
    std::ostringstream why;
    why << v << " is out of range [" << min << ", " << max << "]";
    fail(key, n, why.str());
  }
  return v;
}

long ConfigNode::integer(const std::string& key, long fallback, long min, long max) {
  const YAML::Node n = lookup(key);
  if (!n) return fallback;
  long v = 0;
  if (!n.IsScalar() || !YAML::convert<long>::decode(n, v)) fail(key, n, "expected an integer");
  if (v < min || v > max) {
    fail(key, n, std::to_string(v) + " is out of range [" + std::to_string(min) + ", " + std::to_string(max) + "]");
  }
  return v;
}

bool ConfigNode::flag(const std::string& key, bool fallback) {
  const YAML::Node n = lookup(key);
  if (!n) return fallback;
  bool v = false;
  if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v)) fail(key, n, "expected true or false");
  return v;
}

std::string ConfigNode::text(const std::string& key, const std::string& fallback) {
  const YAML::Node n = lookup(key);
  if (!n) return fallback;
  if (!n.IsScalar()) fail(key, n, "expected a string");
  return n.Scalar();
}

std::string ConfigNode::required_text(const std::string& key) {
  const YAML::Node n = lookup(key);
  if (!n) throw ConfigError(*file_ + ": " + prefix_ + key + ": required");
  return text(key, "");
}

std::string ConfigNode::choice(const std::string& key, const std::string& fallback,
                               const std::vector<std::string>& choices) {
  const std::string v = text(key, fallback);
  std::string valid;
  for (const std::string& c : choices) {
    if (v == c) return v;
    valid += (valid.empty() ? "" : ", ") + c;
  }
  fail(key, lookup(key), "'" + v + "' is not one of: " + valid);
}

std::vector<long> ConfigNode::integers(const std::string& key, const std::vector<long>& fallback, long min, long max,
                                       std::size_t max_count) {
  const YAML::Node n = lookup(key);
  if (!n) return fallback;
  if (!n.IsSequence()) fail(key, n, "expected a list of integers");
  if (n.size() > max_count) fail(key, n, std::to_string(n.size()) + " entries, at most " + std::to_string(max_count));
  std::vector<long> out;
  for (const YAML::Node& item : n) {
    long v = 0;
    if (!item.IsScalar() || !YAML::convert<long>::decode(item, v)) fail(key, item, "expected a list of integers");
    if (v < min || v > max) fail(key, item, std::to_string(v) + " is out of range");
    out.push_back(v);
  }
  return out;
}

ConfigNode& ConfigNode::child(const std::string& key) {
  YAML::Node n = lookup(key);
  if (n && !n.IsMap()) fail(key, n, "expected a mapping of keys to values");
  children_.push_back(ConfigNode(file_, n ? n : YAML::Node(YAML::NodeType::Map), prefix_ + key + ".", overrides_));
  return children_.back();
}

std::vector<std::pair<std::string, std::string>> ConfigNode::string_map(const std::string& key) {
  YAML::Node n = lookup(key);
  std::vector<std::pair<std::string, std::string>> out;
  if (!n) return out;
  if (!n.IsMap()) fail(key, n, "expected a mapping of keys to values");
  for (const auto& kv : n) {
    if (!kv.second.IsScalar()) fail(key + "." + kv.first.as<std::string>(), kv.second, "expected a scalar");
    out.emplace_back(kv.first.as<std::string>(), kv.second.Scalar());
  }
  return out;
}

void ConfigNode::expect_all_used() const {
  for (const auto& kv : node_) {
    const std::string key = kv.first.as<std::string>();
    if (known_.count(key) != 0) continue;
    std::string valid;
    for (const std::string& k : known_) valid += (valid.empty() ? "" : ", ") + k;
    throw ConfigError(where(key, kv.first) + ": " + quoted(prefix_ + key) + ": unknown key (valid here: " + valid + ")");
  }
  for (const ConfigNode& c : children_) c.expect_all_used();
}

std::string ConfigNode::dump() const {
  YAML::Emitter out;
  out << node_;
  return std::string(out.c_str()) + "\n";
}

}  // namespace ddsrl::core
