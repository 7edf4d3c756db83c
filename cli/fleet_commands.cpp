#include <unistd.h>

#include <cstdio>
#include <memory>

#include "cli/commands.hpp"
#include "core/dds/keystore.hpp"
#include "core/dds/participant.hpp"
#include "core/log.hpp"
#include "core/signals.hpp"
#include "experiment/roles.hpp"
#include "experiment/run_config.hpp"
#include "launcher/control.hpp"
#include "launcher/launcher.hpp"
#include "launcher/run_registry.hpp"

namespace ddsrl::cli {
namespace {

struct RoleArgs {
  std::string config;
  std::vector<std::string> overrides;
  experiment::FleetArgs fleet;
};

void add_role_options(CLI::App* cmd, RoleArgs& r) {
  cmd->add_option("config", r.config, "experiment config (YAML) or preset name")->required()->transform(config_file());
  cmd->add_option("--set", r.overrides, "override a config key: dotted.key=value")->take_all();
  cmd->add_option("--qos", r.fleet.qos, "Fast DDS profile file (default: qos/default.xml of the data folder)");
  cmd->add_option("--security", r.fleet.security, "DDS Security keystore (ddsrl security init); this role's identity in it")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--run", r.fleet.run, "run name: the DDS partition every process of the run uses")
      ->default_val("ddsrl")
      ->check(run_name());
  cmd->add_option("--domain", r.fleet.domain, "DDS domain id")->default_val(0)->check(CLI::Range(0, core::dds::kMaxDomain));
  cmd->add_option("--snapshots", r.fleet.snapshot_dir, "folder of this role's snapshots: restored from at start, written to");
  cmd->add_option("--min-version", r.fleet.min_version, "learner: the lowest parameter version to publish");
  cmd->add_option("--min-epoch", r.fleet.min_epoch, "learner: the lowest epoch to publish under (parameters are ordered by epoch, version)");
  cmd->add_option("--index", r.fleet.index, "index within the role")->default_val(0);
  cmd->add_flag("!--no-shared-memory", r.fleet.shared_memory,
                "talk over the QoS profile's other transports only (the launcher's restarts: a dead process's "
                "shared-memory port is not safe to reopen)");
  // By hand, a restart must look like a new incarnation: default to something that changes.
  cmd->add_option("--incarnation", r.fleet.incarnation, "changes at every restart (the launcher counts)")
      ->default_val(static_cast<std::uint32_t>(getpid()));
}

using RoleMain = int (*)(const experiment::RunConfig&, const experiment::FleetArgs&);

void add_role(CLI::App& app, const char* name, const char* what, RoleMain role, int& exit_code) {
  auto args = std::make_shared<RoleArgs>();
  CLI::App* cmd = app.add_subcommand(name, what);
  add_role_options(cmd, *args);
  cmd->callback([args, role, name, &exit_code] {
    core::log::set_source(std::string(name) + "-" + std::to_string(args->fleet.index));
    if (args->fleet.qos.empty()) args->fleet.qos = experiment::default_qos_file();
    const experiment::RunConfig c = experiment::read_config(args->config, args->overrides);
    core::log::info() << "run " << args->fleet.run << " on domain " << args->fleet.domain << ", incarnation "
                      << args->fleet.incarnation << ", config " << args->config << ", QoS " << args->fleet.qos;
    core::install_stop_handlers();
    exit_code = role(c, args->fleet);
  });
}

}  // namespace

void add_fleet_commands(CLI::App& app, int& exit_code) {
  auto launch = std::make_shared<launcher::LaunchOptions>();
  CLI::App* cmd =
      app.add_subcommand("launch", "run a whole fleet (replay, learner, N actors) until the config's stop rule");
  CLI::Option* config = cmd->add_option("config", launch->config, "experiment config or preset name (default: the cartpole_ppo preset)")
      ->transform(config_file());
  CLI::Option* actors =
      cmd->add_option("--actors", launch->actors, "actor processes (default: fleet.actors, 4)")->check(CLI::Range(1, 256));
  CLI::Option* qos = cmd->add_option("--qos", launch->qos, "Fast DDS profile file (default: qos/default.xml of the data folder)")
      ->check(CLI::ExistingFile);
  CLI::Option* keystore =
      cmd->add_option("--security", launch->security, "DDS Security keystore (ddsrl security init), passed to every process")
          ->check(CLI::ExistingDirectory);
  CLI::Option* set = cmd->add_option("--set", launch->overrides, "override a config key: dotted.key=value")->take_all();
  CLI::Option* run_dir = cmd->add_option("--run-dir", launch->run_dir, "run folder (default: runs/RUN)");
  CLI::Option* run = cmd->add_option("--run", launch->run, "run name and DDS partition (default: CONFIG-TIME-PID)")
      ->check(run_name());
  CLI::Option* domain = cmd->add_option("--domain", launch->domain, "DDS domain id (default: from the process id)")
      ->check(CLI::Range(0, core::dds::kMaxDomain));
  CLI::Option* resume =
      cmd->add_option("--resume", launch->resume, "continue the run of this run folder (its launcher and processes died)");
  CLI::Option* remote = cmd->add_flag(
      "--remote-actors", launch->remote_actors,
      "start no actor here: the config's fleet.actors actors join from other hosts (ddsrl actor CONFIG --index I)");
  CLI::Option* overwrite =
      cmd->add_flag("--overwrite", launch->overwrite, "start a new run in a run folder that holds one, removing its files");
  // A resumed run is the run as it was (its folder's config, name, domain and QoS): what would
  // change it is a wrong command line (the launcher refuses it too, for callers of launch()).
  for (CLI::Option* changes : {config, actors, qos, keystore, set, run_dir, run, domain, remote, overwrite}) {
    resume->excludes(changes);
  }
  cmd->add_flag("--json", launch->json, "print the summary as one JSON object last");
  cmd->callback([launch, &exit_code] {
    launch->log_level = core::log::level_name(core::log::level());
    exit_code = launcher::launch(*launch);
  });

  add_role(app, "replay", "serve the run's replay tables over DDS", experiment::run_replay, exit_code);
  add_role(app, "learner", "train from the replay service and publish parameters", experiment::run_learner, exit_code);
  add_role(app, "actor", "step environments and publish experience", experiment::run_actor, exit_code);

  CLI::App* clean = app.add_subcommand(
      "clean", "remove the Fast DDS files (/dev/shm) of runs whose launcher is gone; never a live run's");
  clean->callback([&exit_code] {
    const launcher::RunRegistry::Cleaned c = launcher::RunRegistry().clean_dead_runs();
    std::printf("removed %d Fast DDS files and %d benchmark folders of %zu dead runs%s", c.files, c.scratch_folders,
                c.runs.size(), c.runs.empty() ? "\n" : ":");
    for (std::size_t i = 0; i < c.runs.size(); ++i) std::printf(" %s%s", c.runs[i].c_str(), i + 1 < c.runs.size() ? "," : "\n");
    for (const std::string& entry : c.unreadable) {
      std::fprintf(stderr, "ddsrl clean: dropped the unreadable registry entry %s (no file it may name was removed)\n",
                   entry.c_str());
    }
    exit_code = 0;
  });

  CLI::App* security = app.add_subcommand("security", "DDS Security keystores");
  security->require_subcommand(1);
  auto ks = std::make_shared<std::pair<std::string, core::dds::KeystoreOptions>>();
  CLI::App* init = security->add_subcommand(
      "init", "create a keystore: two CAs, one identity per role, signed governance and per-role permissions");
  init->add_option("dir", ks->first, "the keystore folder (must not exist)")->required();
  init->add_option("--days", ks->second.days, "validity of the certificates and permissions, in days")
      ->capture_default_str()
      ->check(CLI::Range(1, 36500));
  // Tests: certificates that start this many days ago (expired when more than --days).
  init->add_option("--backdate", ks->second.days_before_now)->group("")->check(CLI::Range(0, 36500));
  init->callback([ks, &exit_code] {
    core::dds::init_keystore(ks->first, ks->second);
    std::printf("keystore %s: identities", ks->first.c_str());
    for (const char* r : core::dds::kRoles) std::printf(" %s", r);
    std::printf(" (valid %d days); the CA keys are in %s/private: keep them off the fleet's hosts\n", ks->second.days,
                ks->first.c_str());
    exit_code = 0;
  });

  auto control = std::make_shared<launcher::ControlRequest>();
  CLI::App* c = app.add_subcommand("control", "send stop or checkpoint to every process of a run");
  c->add_option("command", control->command, "stop | checkpoint")->required()->check(CLI::IsMember({"stop", "checkpoint"}));
  c->add_option("--path", control->path, "checkpoint: a relative path under RUN/checkpoints; the learner writes its policy there, the replay PATH.TABLE.table (a replay shard PATH.shard-R.TABLE.table)")
      ->check(checkpoint_path());
  c->add_option("--run", control->run, "run name (the DDS partition)")->required()->check(run_name());
  c->add_option("--domain", control->domain, "DDS domain id")->default_val(0)->check(CLI::Range(0, core::dds::kMaxDomain));
  c->add_option("--qos", control->qos, "Fast DDS profile file (default: qos/default.xml of the data folder)");
  c->add_option("--security", control->security, "DDS Security keystore (ddsrl security init): its launcher identity")
      ->check(CLI::ExistingDirectory);
  c->add_option("--expect", control->expect, "processes that must be listening (and acknowledge)")
      ->default_val(1)
      ->check(CLI::Range(1, 100000));
  c->add_option("--wait", control->wait_seconds, "seconds to wait for them")
      ->default_val(20)
      ->check(finite_number() & CLI::Range(0.0, 86400.0));
  c->callback([control, &exit_code] {
    core::log::set_source("control");
    exit_code = launcher::send_control(*control);
  });
}

}  // namespace ddsrl::cli
