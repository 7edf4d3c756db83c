// Policy files: a small self-describing header (magic, version, JSON metadata naming the
// environment and algorithm) followed by the algorithm's payload (networks). The metadata is
// text the caller chooses; this layer only frames it.
#pragma once

#include <iosfwd>
#include <string>

namespace ddsrl::core {

void write_checkpoint_header(std::ostream& out, const std::string& metadata);
// Returns the metadata; throws std::runtime_error on a file that is not a ddsrl checkpoint,
// of another version, or truncated.
std::string read_checkpoint_header(std::istream& in);

}  // namespace ddsrl::core
