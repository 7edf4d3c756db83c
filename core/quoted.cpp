#include "core/quoted.hpp"

namespace ddsrl::core {

std::string quoted(const std::string& text, std::size_t limit) {
  const bool cut = text.size() > limit;
  std::string out = cut ? text.substr(0, limit) : text;
  for (char& c : out) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
  }
  if (cut) out += "... (" + std::to_string(text.size()) + " bytes)";
  return out;
}

}  // namespace ddsrl::core
