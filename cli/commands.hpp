// The `ddsrl` command line: argument wiring only. Each add_* adds one family of subcommands
// to the app; their callbacks call into the folder that does the job and set `exit_code`.
#pragma once

#include <CLI/CLI.hpp>

namespace ddsrl::cli {

void add_env_commands(CLI::App& app, int& exit_code);    // env list | trace | bench | demo
void add_train_commands(CLI::App& app, int& exit_code);  // train, eval
void add_fleet_commands(CLI::App& app, int& exit_code);  // launch, replay, learner, actor, control
void add_bench_commands(CLI::App& app, int& exit_code);  // bench nn | transport
void add_watch_commands(CLI::App& app, int& exit_code);  // top, report

// Exit statuses, the same for every subcommand (`ddsrl --help` shows this text, README.md too).
inline constexpr int kExitUsage = 64;
inline constexpr const char* kExitStatuses =
    "Exit statuses:\n"
    "  0    done: the run met its stop rule (with a target: reached it), the command succeeded\n"
    "  1    an error: a bad config or QoS file, a replay or learner that died, a fleet never ready\n"
    "  2    launch: the budget ran out below the target return (train says it in its summary)\n"
    "  3    launch: stopped from outside, by a stop Control of another participant or a signal\n"
    "       to a replay or learner (who: in the reason and summary.json)\n"
    "  64   the command line was wrong (an unknown option, a failed check): the message says what\n"
    "  130  interrupted (SIGINT or SIGTERM to the command; a short command dies by SIGINT,\n"
    "       which a shell shows as 130)\n"
    "  143  launch: SIGTERM, after the processes wrote their snapshots (resumable: launch --resume)\n"
    "The roles (replay, learner, actor) exit 0 when a signal or a stop Control stops them.";

// A config argument: an existing file, or a preset's name ("cartpole_dqn") from the data
// folder's configs/ (core/data_files.hpp); replaced by the file's path.
CLI::Validator config_file();
// A finite number: CLI::Range lets NaN through (every comparison with it is false).
CLI::Validator finite_number();
// A run name that core::dds::run_name_problem() accepts (a DDS partition without wildcards),
// or (empty_means_all) an empty one: every run.
CLI::Validator run_name(bool empty_means_all = false);
// A path confined to RUN/checkpoints (core::confined_path), as `control checkpoint --path` takes.
CLI::Validator checkpoint_path();

}  // namespace ddsrl::cli
