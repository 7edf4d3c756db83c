// `ddsrl launch [CONFIG]`: one replay, one learner and N actor processes of this binary in
// their own DDS domain and partition, started, watched and stopped by this one command (see
// the `launch` section of README.md for the run folder it leaves and its exit status).
#pragma once

#include <CLI/CLI.hpp>

namespace ddsrl::fleet {

void add_launch_command(CLI::App& app, int& exit_code);

}  // namespace ddsrl::fleet
