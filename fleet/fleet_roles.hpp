// The three fleet roles as commands: `ddsrl replay|learner|actor CONFIG`, each one process
// that finds the others through DDS alone (same --domain, --run and --qos). The launcher
// (fleet/launch_command) starts them; they can as well be started by hand on several
// terminals or hosts. This file maps a RunConfig onto each role's options.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>

#include "actor/actor_node.hpp"
#include "fleet/run_config.hpp"
#include "learner/learner_node.hpp"
#include "replay/replay_service.hpp"

namespace ddsrl::fleet {

// Where the processes of one run meet.
struct FleetArgs {
  std::string qos;           // a Fast DDS profile file with the ddsrl profiles
  std::string run = "ddsrl";  // the DDS partition
  int domain = 0;
  std::uint32_t index = 0;
  std::uint32_t incarnation = 0;
};

// deploy/qos/default.xml of this source tree.
std::string default_qos_file();

// Each role's options from the run config. Throw core::ConfigError (naming `config_path`) for
// what the fleet cannot run, e.g. per-actor observation normalization.
replay::ReplayServiceOptions replay_options(const RunConfig& c, const FleetArgs& a, const std::string& config_path);
learner::LearnerNodeOptions learner_options(const RunConfig& c, const FleetArgs& a, const std::string& config_path);
actor::ActorNodeOptions actor_options(const RunConfig& c, const FleetArgs& a, const std::string& config_path);

// Adds `replay`, `learner` and `actor`; each sets exit_code when it finishes.
void add_role_commands(CLI::App& app, int& exit_code);

}  // namespace ddsrl::fleet
