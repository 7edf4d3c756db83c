// The `ddsrl env ...` subcommands: list, trace, bench, demo.
#pragma once

#include <CLI/CLI.hpp>

namespace ddsrl::fleet {

// Adds `env` and its subcommands to `app`. Each subcommand's callback sets `exit_code`.
void add_env_commands(CLI::App& app, int& exit_code);

}  // namespace ddsrl::fleet
