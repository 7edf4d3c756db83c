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
  fs::create_directories(file.parent_path(), ec);
  if (ec) return file.parent_path().string() + ": cannot be made (" + ec.message() + ")";
  const fs::path root = fs::canonical(base, ec);
  if (ec) return base.string() + ": " + ec.message();
  const fs::path folder = fs::canonical(file.parent_path(), ec);
  if (ec) return file.parent_path().string() + ": " + ec.message();
  const auto [r, f] = std::mismatch(root.begin(), root.end(), folder.begin(), folder.end());
  if (r != root.end()) {
    return file.parent_path().string() + " resolves to " + folder.string() + ", outside " + root.string() +
           " (a symbolic link under it)";
  }
  if (fs::is_symlink(fs::symlink_status(file, ec))) return file.string() + ": a symbolic link, not written through";
  return "";
}

}  // namespace ddsrl::core
