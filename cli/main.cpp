// The one ddsrl binary; every role and tool is a subcommand.
#include <CLI/CLI.hpp>
#include <iostream>

#include "cli/commands.hpp"
#include "core/log.hpp"
#include "core/signals.hpp"

int main(int argc, char** argv) {
  ddsrl::core::exit_on_stop_signals();  // the long-running commands replace it with their stop flag
  CLI::App app{"ddsrl: distributed reinforcement learning over DDS"};
  app.require_subcommand(1);
  app.footer(ddsrl::cli::kExitStatuses);
  // Before the subcommands: they inherit it, so `ddsrl launch --log-level debug` works too.
  app.fallthrough();
  std::string log_level = "info";
  app.add_option("--log-level", log_level, std::string("log lines below this level are dropped: ") +
                                               ddsrl::core::log::level_names())
      ->capture_default_str()
      ->check([](const std::string& v) {
        return ddsrl::core::log::parse_level(v) ? std::string() : "not a log level (" +
                                                                        std::string(ddsrl::core::log::level_names()) + ")";
      })
      ->each([](const std::string& v) { ddsrl::core::log::set_level(*ddsrl::core::log::parse_level(v)); });
  int exit_code = 0;
  ddsrl::cli::add_env_commands(app, exit_code);
  ddsrl::cli::add_train_commands(app, exit_code);
  ddsrl::cli::add_bench_commands(app, exit_code);
  ddsrl::cli::add_fleet_commands(app, exit_code);
  ddsrl::cli::add_watch_commands(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // CLI11 numbers its errors 100 and up (105 for a failed check); a user needs one status
    // for "the command line was wrong", the BSD sysexits' EX_USAGE.
    app.exit(e);
    return ddsrl::cli::kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "ddsrl: " << e.what() << '\n';
    return 1;
  }
  return exit_code;
}
