// Text that came from the outside (a command line, a config, a Control command) as messages
// quote it: a hostile value can be a megabyte or carry terminal escapes, and an error message
// must stay readable and harmless on a terminal.
#pragma once

#include <cstddef>
#include <string>

namespace ddsrl::core {

// `text` with every control character (below 0x20, and 0x7f) and every byte that is not part of
// a valid UTF-8 sequence shown as '?', cut to its first `limit` bytes (less, not to split a
// character) followed by "... (N bytes)" when longer. No quotes are added.
std::string quoted(const std::string& text, std::size_t limit = 80);

}  // namespace ddsrl::core
