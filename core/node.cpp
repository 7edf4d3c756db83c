#include "core/node.hpp"

#include <csignal>

namespace ddsrl::core {
namespace {
std::atomic<bool> g_stop{false};
extern "C" void on_stop_signal(int) { g_stop.store(true); }
}  // namespace

void install_stop_handlers() {
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

bool stop_requested() { return g_stop.load(); }
void request_stop() { g_stop.store(true); }

NodeLink::NodeLink(dds::Participant& participant, NodeId id, dds::Signal* signal)
    : id_(std::move(id)),
      status_(participant.writer<msg::Status>(dds::profile::kStatusWriter)),
      control_(participant.reader<msg::Control>(dds::profile::kControlReader, signal)) {}

double NodeLink::seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void NodeLink::heartbeat(const std::string& state, const std::function<void(msg::Status&)>& fill, bool force) {
  const auto now = std::chrono::steady_clock::now();
  // A change of state is news at once (the launcher waits for "ready").
  if (!force && state == last_state_ && now - last_ < std::chrono::milliseconds(500)) return;
  last_ = now;
  last_state_ = state;
  msg::Status s;
  stamp(id_, s);
  s.sequence_number(sequence_++);
  s.state(state);
  s.seconds(seconds());
  if (fill) fill(s);
  // Status is KEEP_LAST: a write only waits when the transport is congested.
  status_->write(s, now + std::chrono::milliseconds(200));
}

bool NodeLink::take_commands(const std::function<void(const std::string& path)>& checkpoint) {
  bool stop = false;
  msg::Control c;
  while (control_->take(c)) {
    if (c.command() == "stop") stop = true;
    if (c.command() == "checkpoint" && checkpoint) checkpoint(c.path());
  }
  return stop;
}

}  // namespace ddsrl::core
