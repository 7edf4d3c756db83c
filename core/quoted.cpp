#include "core/quoted.hpp"

namespace ddsrl::core {

std::string quoted(const std::string& text, std::size_t limit) {
  const bool cut = text.size() > limit;
  std::size_t end = cut ? limit : text.size();
  while (cut && end > 0 && (static_cast<unsigned char>(text[end]) & 0xC0) == 0x80) --end;  // not inside a UTF-8 character
  std::string out = text.substr(0, end);
  // Valid UTF-8 is kept; a control character, or a byte of no valid sequence, is shown as '?'.
  for (std::size_t i = 0; i < out.size();) {
    const auto c = static_cast<unsigned char>(out[i]);
    const std::size_t n = c < 0x80 ? 1 : c >= 0xC2 && c <= 0xDF ? 2 : c >= 0xE0 && c <= 0xEF ? 3 : c >= 0xF0 && c <= 0xF4 ? 4 : 0;
    bool valid = n > 0 && i + n <= out.size();
    for (std::size_t k = 1; valid && k < n; ++k) valid = (static_cast<unsigned char>(out[i + k]) & 0xC0) == 0x80;
    if (!valid) {
      out[i++] = '?';
      continue;
    }
    if (n == 1 && (c < 0x20 || c == 0x7f)) out[i] = '?';
    i += n;
  }
  if (cut) out += "... (" + std::to_string(text.size()) + " bytes)";
  return out;
}

}  // namespace ddsrl::core
