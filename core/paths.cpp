#include "core/paths.hpp"

#include <algorithm>

#include "core/quoted.hpp"

namespace ddsrl::core {

std::filesystem::path confined_path(const std::filesystem::path& base, const std::string& requested, std::string& why) {
  why.clear();
  const std::filesystem::path p(requested);
  if (requested.empty() || p.is_absolute()) {
    why = "'" + quoted(requested) + "' is not a relative path inside the run folder";
    return {};
  }
  int parts = 0;
  for (const auto& part : p) {
    const std::string name = part.string();
    const bool plain = !name.empty() && name.size() <= 128 && name != "." && name != ".." &&
                       name.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789._-") ==
                           std::string::npos;
    if (!plain || ++parts > 16) {
      why = "'" + quoted(requested) + "' must be plain names under the run folder (no '..', no odd characters)";
      return {};
    }
  }
  return base / p;
}

std::string make_confined_folders(const std::filesystem::path& base, const std::filesystem::path& file) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(base, ec);
  const fs::path root = fs::canonical(base, ec);
  if (ec) return base.string() + ": " + ec.message();
  // Whether `p` (which exists) resolves inside the root.
  const auto inside = [&root](const fs::path& p, std::string& why) {
    std::error_code e;
    const fs::path real = fs::canonical(p, e);
    if (e) return why = p.string() + ": " + e.message(), false;
    if (std::mismatch(root.begin(), root.end(), real.begin(), real.end()).first == root.end()) return true;
    why = p.string() + " resolves to " + real.string() + ", outside " + root.string() + " (a symbolic link under it)";
    return false;
  };
  // The deepest folder that exists is checked before anything is made under it: a link must
  // not get even an empty folder made outside.
  fs::path existing = file.parent_path();
  while (!fs::exists(existing, ec) && existing.has_relative_path() && existing != base) existing = existing.parent_path();
  std::string why;
  if (!inside(existing, why)) return why;
  fs::create_directories(file.parent_path(), ec);
  if (ec) return file.parent_path().string() + ": cannot be made (" + ec.message() + ")";
  if (!inside(file.parent_path(), why)) return why;  // a link planted meanwhile
  if (fs::is_symlink(fs::symlink_status(file, ec))) return file.string() + ": a symbolic link, not written through";
  return "";
}

}  // namespace ddsrl::core
