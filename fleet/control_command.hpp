// `ddsrl control stop|checkpoint`: sends a Control command to every process of a run, e.g.
// one started by hand (`ddsrl launch` sends its own stop).
#pragma once

#include <CLI/CLI.hpp>

namespace ddsrl::fleet {

void add_control_command(CLI::App& app, int& exit_code);

}  // namespace ddsrl::fleet
