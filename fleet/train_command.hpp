// `ddsrl train` and `ddsrl eval`: the learning components composed in one process, no DDS.
#pragma once

#include <CLI/CLI.hpp>

namespace ddsrl::fleet {

// Adds `train` and `eval` to `app`. Each callback sets `exit_code`.
void add_train_commands(CLI::App& app, int& exit_code);

}  // namespace ddsrl::fleet
