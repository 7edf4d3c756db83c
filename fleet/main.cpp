// The one ddsrl binary; every role and tool is a subcommand.
#include <CLI/CLI.hpp>
#include <iostream>

#include "fleet/bench_nn.hpp"
#include "fleet/control_command.hpp"
#include "fleet/env_commands.hpp"
#include "fleet/fleet_roles.hpp"
#include "fleet/launch_command.hpp"
#include "fleet/train_command.hpp"

int main(int argc, char** argv) {
  CLI::App app{"ddsrl: distributed reinforcement learning over DDS"};
  app.require_subcommand(1);
  int exit_code = 0;
  ddsrl::fleet::add_env_commands(app, exit_code);
  ddsrl::fleet::add_train_commands(app, exit_code);
  ddsrl::fleet::add_bench_commands(app, exit_code);
  ddsrl::fleet::add_role_commands(app, exit_code);
  ddsrl::fleet::add_launch_command(app, exit_code);
  ddsrl::fleet::add_control_command(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::cerr << "ddsrl: " << e.what() << '\n';
    return 1;
  }
  return exit_code;
}
