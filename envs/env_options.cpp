#include "envs/env_options.hpp"

#include <charconv>
#include <cmath>
#include <sstream>

#include "envs/env.hpp"

namespace ddsrl::envs {

std::string shown(std::string text) {
  const std::size_t size = text.size();
  if (size > 64) text.resize(64);
  // Ids, keys and values are ASCII: any other byte (half a character, invalid UTF-8) is shown too.
  for (char& c : text) c = static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f ? '?' : c;
  return size > 64 ? text + "... (" + std::to_string(size) + " bytes)" : text;
}

EnvOptions::EnvOptions(std::string context, std::map<std::string, std::string> values)
    : context_(shown(std::move(context))), values_(std::move(values)) {}

EnvOptions EnvOptions::parse(std::string context, const std::vector<std::string>& items) {
  std::map<std::string, std::string> values;
  for (const std::string& item : items) {
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw EnvError(shown(context) + ": option '" + shown(item) + "' is not of the form key=value");
    }
    const std::string key = item.substr(0, eq);
    if (!values.emplace(key, item.substr(eq + 1)).second) {
      throw EnvError(shown(context) + ": option '" + shown(key) + "' is given twice");
    }
  }
  return EnvOptions(std::move(context), std::move(values));
}

const std::string* EnvOptions::find(const std::string& key) {
  known_.insert(key);
  const auto it = values_.find(key);
  return it == values_.end() ? nullptr : &it->second;
}

void EnvOptions::fail(const std::string& key, const std::string& value,
                      const std::string& why) const {
  throw EnvError(context_ + ": option " + shown(key) + "=" + shown(value) + ": " + why);
}

double EnvOptions::number(const std::string& key, double fallback, double min, double max) {
  const std::string* text = find(key);
  if (text == nullptr) return fallback;
  double v = 0.0;
  const auto [end, ec] = std::from_chars(text->data(), text->data() + text->size(), v);
  if (ec != std::errc() || end != text->data() + text->size() || !std::isfinite(v)) {
    fail(key, *text, "not a finite number");
  }
  if (v < min || v > max) {
    std::ostringstream range;
    range << "out of range [" << min << ", " << max << "]";
    fail(key, *text, range.str());
  }
  return v;
}

int EnvOptions::integer(const std::string& key, int fallback, int min, int max) {
  const std::string* text = find(key);
  if (text == nullptr) return fallback;
  int v = 0;
  const auto [end, ec] = std::from_chars(text->data(), text->data() + text->size(), v);
  if (ec != std::errc() || end != text->data() + text->size()) fail(key, *text, "not an integer");
  if (v < min || v > max) {
    fail(key, *text, "out of range [" + std::to_string(min) + ", " + std::to_string(max) + "]");
  }
  return v;
}

bool EnvOptions::flag(const std::string& key, bool fallback) {
  const std::string* text = find(key);
  if (text == nullptr) return fallback;
  if (*text == "true" || *text == "1") return true;
  if (*text == "false" || *text == "0") return false;
  fail(key, *text, "expected true or false");
}

std::string EnvOptions::choice(const std::string& key, const std::string& fallback,
                               std::initializer_list<const char*> choices) {
  const std::string* text = find(key);
  if (text == nullptr) return fallback;
  std::string valid;
  for (const char* c : choices) {
    if (*text == c) return *text;
    valid += valid.empty() ? c : std::string(", ") + c;
  }
  fail(key, *text, "expected one of: " + valid);
}

void EnvOptions::expect_all_used() const {
  for (const auto& [key, value] : values_) {
    if (known_.count(key) != 0) continue;
    std::string valid;
    for (const std::string& k : known_) valid += valid.empty() ? k : ", " + k;
    throw EnvError(context_ + ": unknown option '" + shown(key) + "'" +
                   (valid.empty() ? std::string(" (it takes no options)")
                                  : " (valid: " + valid + ")"));
  }
}

}  // namespace ddsrl::envs
