// `ddsrl bench nn`: learner and inference throughput on one thread.
#pragma once

#include <CLI/CLI.hpp>

namespace ddsrl::fleet {

// Adds `bench` with its `nn` subcommand to `app`.
void add_bench_commands(CLI::App& app, int& exit_code);

}  // namespace ddsrl::fleet
