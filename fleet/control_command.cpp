#include "fleet/control_command.hpp"

#include <chrono>
#include <iostream>

#include "core/dds/participant.hpp"
#include "core/node.hpp"
#include "fleet/fleet_roles.hpp"

namespace ddsrl::fleet {
namespace {

struct ControlArgs {
  std::string command, path, qos, run;
  int domain = 0;
  int expect = 1;
  double wait_seconds = 20;
};

int run_control(const ControlArgs& a) {
  using Clock = std::chrono::steady_clock;
  if (a.command == "checkpoint" && a.path.empty()) throw std::runtime_error("checkpoint needs --path");
  core::dds::Participant participant({a.qos.empty() ? default_qos_file() : a.qos, a.domain, a.run, "control"});
  auto writer = participant.writer<msg::Control>(core::dds::profile::kControlWriter);
  // Control is volatile: wait until the run's processes are listening.
  const auto deadline = Clock::now() + std::chrono::milliseconds(static_cast<long>(a.wait_seconds * 1000));
  if (!writer->wait_for_matched(a.expect, deadline)) {
    std::cerr << "ddsrl control: " << writer->matched() << " of the expected " << a.expect
              << " processes of run '" << a.run << "' on domain " << a.domain << " are listening\n";
    return 1;
  }
  msg::Control c;
  core::stamp(core::NodeId{a.run, "control", 0, 0}, c);
  c.command_id(static_cast<unsigned long long>(std::chrono::system_clock::now().time_since_epoch().count()));
  c.command(a.command);
  c.path(a.path);
  if (!writer->write(c, deadline) || !writer->wait_for_acknowledgments(deadline)) {
    std::cerr << "ddsrl control: the command was not acknowledged by every process\n";
    return 1;
  }
  std::cout << a.command << " delivered to " << writer->matched() << " processes of run " << a.run << '\n';
  return 0;
}

}  // namespace

void add_control_command(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<ControlArgs>();
  CLI::App* cmd = app.add_subcommand("control", "send stop or checkpoint to every process of a run");
  cmd->add_option("command", a->command, "stop | checkpoint")->required()->check(CLI::IsMember({"stop", "checkpoint"}));
  cmd->add_option("--path", a->path, "checkpoint: the learner writes its policy here, the replay PATH.TABLE.table");
  cmd->add_option("--run", a->run, "run name (the DDS partition)")->required();
  cmd->add_option("--domain", a->domain, "DDS domain id")->default_val(0)->check(CLI::Range(0, 232));
  cmd->add_option("--qos", a->qos, "Fast DDS profile file (default: deploy/qos/default.xml)");
  cmd->add_option("--expect", a->expect, "processes that must be listening (and acknowledge)")->default_val(1);
  cmd->add_option("--wait", a->wait_seconds, "seconds to wait for them")->default_val(20);
  cmd->callback([a, &exit_code] { exit_code = run_control(*a); });
}

}  // namespace ddsrl::fleet
