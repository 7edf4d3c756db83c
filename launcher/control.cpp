#include "launcher/control.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <stdexcept>
#include <thread>
#include <vector>

#include "core/dds/node.hpp"
#include "core/dds/participant.hpp"
#include "core/log.hpp"
#include "core/paths.hpp"
#include "experiment/roles.hpp"

namespace ddsrl::launcher {

int send_control(const ControlRequest& a) {
  using Clock = std::chrono::steady_clock;
  const bool checkpoint = a.command == "checkpoint";
  if (checkpoint) {
    if (a.path.empty()) throw std::runtime_error("checkpoint needs --path");
    // The processes refuse it too; saying so here saves a round trip and names the rule.
    std::string why;
    if (core::confined_path("checkpoints", a.path, why).empty())
      throw std::runtime_error("--path '" + a.path + "': " + why + " (it is relative to RUN/checkpoints)");
  }
  core::dds::ParticipantOptions po{
      .qos_file = a.qos.empty() ? experiment::default_qos_file() : a.qos, .domain = a.domain, .run = a.run, .name = "control"};
  po.security = a.security;
  po.identity = "launcher";  // the one identity besides the launcher's own allowed to publish Control
  const auto deadline = Clock::now() + std::chrono::milliseconds(static_cast<long>(a.wait_seconds * 1000));
  std::unique_ptr<core::dds::Participant> participant;
  std::unique_ptr<core::dds::Writer<msg::Control>> writer;
  std::unique_ptr<core::dds::Reader<msg::Status>> status;
  // Wait until the run's processes are listening: at least `expect` of them, and no more
  // arriving. Readers match one by one (with DDS Security only after each handshake), and the
  // command is volatile: one written at the first match would miss the rest. So the count
  // must hold still for kSettle and, with security, every handshake must have ended: a
  // listener whose handshake Fast DDS 2.9 left open for good (Participant::
  // stalled_handshakes) never matches. A handshake open for kRebuildAfter gets a new
  // participant (a new handshake), twice at most.
  constexpr auto kSettle = std::chrono::seconds(1);
  constexpr auto kRebuildAfter = std::chrono::seconds(5);
  for (int rebuilds = 0;; ++rebuilds) {
    writer.reset();
    status.reset();
    participant = std::make_unique<core::dds::Participant>(po);
    writer = participant->writer<msg::Control>(core::dds::profile::kControlWriter);
    // Created before the command goes out so that no answer can be missed.
    if (checkpoint) status = participant->reader<msg::Status>(core::dds::profile::kStatusReader);
    bool rebuild = false;
    int count = -1;
    Clock::time_point since = Clock::now();
    while (Clock::now() < deadline) {
      if (writer->matched() != count) {
        count = writer->matched();
        since = Clock::now();
      }
      if (count >= a.expect && Clock::now() - since >= kSettle &&
          participant->stalled_handshakes(Clock::duration::zero()).empty()) {
        break;  // settled
      }
      if (rebuilds < 2) {
        const std::string stall = participant->handshake_stall(kRebuildAfter);
        rebuild = !stall.empty();
        if (rebuild) {
          core::log::warn() << stall;
          break;
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (!rebuild) break;  // settled, or out of time, or rebuilt enough
  }
  if (writer->matched() < a.expect) {
    core::log::error() << writer->matched() << " of the expected " << a.expect << " processes of run '" << a.run
                       << "' on domain " << a.domain << " are listening";
    return 1;
  }
  msg::Control c;
  // Its process id as its incarnation: the processes it stops say who stopped them.
  core::dds::stamp(core::dds::NodeId{a.run, "control", 0, static_cast<std::uint32_t>(getpid())}, c);
  // Microseconds: unique enough, and exact in the double a Status counter carries (< 2^53).
  const auto id = static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
  c.command_id(id);
  c.command(a.command);
  c.path(a.path);
  // Delivery has time of its own: waiting for the listeners may have used up --wait.
  const auto delivery = std::max(deadline, Clock::now() + std::chrono::seconds(5));
  // Counted now: a stopped process leaves, and would be gone from matched() once it acknowledged.
  const int listeners = writer->matched();
  if (!writer->write(c, delivery) || !writer->wait_for_acknowledgments(delivery)) {
    core::log::error() << "the command was not acknowledged by every process";
    return 1;
  }
  std::cout << a.command << " delivered to " << listeners << " processes of run " << a.run << '\n';
  if (!checkpoint) return 0;
  // Delivered is not written: wait until `expect` processes report this command's outcome,
  // the launcher not among them (it is counted as a listener, as for stop, but writes nothing;
  // its own Status says it is there).
  const auto reports = std::max(deadline, Clock::now() + std::chrono::seconds(10));  // writing takes a while
  std::map<std::string, bool> outcome;  // "role-index" -> written
  bool launcher = false;
  const auto wanted = [&] { return std::max(1, a.expect - (launcher ? 1 : 0)); };
  msg::Status s;
  while (static_cast<int>(outcome.size()) < wanted() && Clock::now() < reports) {
    bool any = false;
    while (status->take(s)) {
      any = true;
      launcher |= s.role() == "launcher";
      double seen = -1, ok = 0;
      for (const auto& counter : s.counters()) {
        if (counter.name() == "checkpoint.id") seen = counter.value();
        if (counter.name() == "checkpoint.ok") ok = counter.value();
      }
      if (seen == static_cast<double>(id)) outcome[s.role() + "-" + std::to_string(s.index())] = ok == 1.0;
    }
    if (!any) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  int failed = 0;
  for (const auto& [who, ok] : outcome) {
    if (!ok) ++failed;
    std::cout << "  " << who << (ok ? ": written" : ": NOT written (its log says why)") << '\n';
  }
  if (static_cast<int>(outcome.size()) < wanted()) {
    core::log::error() << "only " << outcome.size() << " of " << wanted() << " processes reported the checkpoint";
    return 1;
  }
  if (failed > 0) {
    core::log::error() << failed << " processes did not write their checkpoint";
    return 1;
  }
  std::cout << "checkpoint written under " << (std::filesystem::path("RUN") / "checkpoints" / a.path).string() << '\n';
  return 0;
}

}  // namespace ddsrl::launcher
