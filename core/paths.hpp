// Paths that come from the outside (a Control command's checkpoint path) made safe: confined to
// a folder the process owns, so that a remote command can never write anywhere else.
#pragma once

#include <filesystem>
#include <string>

namespace ddsrl::core {

// `base`/`requested` when `requested` is a relative path of plain names (no "..", ".", empty
// or absolute part, at most 16 levels, each 1..128 of [A-Za-z0-9._-]); otherwise an empty path,
// with the reason in `why`.
std::filesystem::path confined_path(const std::filesystem::path& base, const std::string& requested, std::string& why);

// Makes `base` and the folders of `file` (a confined_path() result under `base`) and checks
// that they resolve inside `base`: confined_path() is lexical, and a link planted under `base`
// ("checkpoints/x -> /tmp") must not carry a write outside it. Returns "" or why not.
std::string make_confined_folders(const std::filesystem::path& base, const std::filesystem::path& file);

}  // namespace ddsrl::core
