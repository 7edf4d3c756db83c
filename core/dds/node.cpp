#include "core/dds/node.hpp"

#include <csignal>
#include <cstring>
#include <utility>
#include <vector>

#include "core/dds/wire.hpp"
#include "core/log.hpp"
#include "core/signals.hpp"

namespace ddsrl::core::dds {

std::string StopCause::describe() const {
  if (kind == kControl) {
    return "a stop Control from " + by.role + "-" + std::to_string(by.index) + " (incarnation " +
           std::to_string(by.incarnation) + ")";
  }
  if (kind == kSignal) {
    const char* name = signal == SIGTERM ? " (SIGTERM)" : signal == SIGINT ? " (SIGINT)" : "";
    return "signal " + std::to_string(signal) + name;
  }
  return "";
}

void StopCause::add_counters(Metrics& c) const {
  if (kind == kSignal) c.push_back({"stop.signal", static_cast<double>(signal)});
  if (kind == kControl) {
    c.push_back({"stop.from." + by.role + ".index", static_cast<double>(by.index)});
    c.push_back({"stop.from." + by.role + ".incarnation", static_cast<double>(by.incarnation)});
  }
}

std::optional<StopCause> StopCause::from_counters(const Metrics& counters) {
  StopCause cause;
  const std::string from = "stop.from.", index = ".index", incarnation = ".incarnation";
  const auto ends_with = [](const std::string& s, const std::string& end) {
    return s.size() > end.size() && s.compare(s.size() - end.size(), end.size(), end) == 0;
  };
  for (const Metric& m : counters) {
    if (m.name == "stop.signal") {
      cause.kind = kSignal;
      cause.signal = static_cast<int>(m.value);
    } else if (m.name.rfind(from, 0) == 0 && (ends_with(m.name, index) || ends_with(m.name, incarnation))) {
      const bool is_index = ends_with(m.name, index);
      const std::size_t end = m.name.size() - (is_index ? index : incarnation).size();
      if (end <= from.size()) continue;
      cause.kind = kControl;
      cause.by.role = m.name.substr(from.size(), end - from.size());
      (is_index ? cause.by.index : cause.by.incarnation) = static_cast<std::uint32_t>(m.value);
    }
  }
  if (cause.kind == kNone) return std::nullopt;
  return cause;
}

NodeLink::NodeLink(Participant& participant, NodeId id, Signal* signal)
    : id_(std::move(id)),
      gate_(id_.run),
      status_(participant.writer<msg::Status>(profile::kStatusWriter)),
      control_(participant.reader<msg::Control>(profile::kControlReader, signal)),
      roster_(participant.reader<msg::Roster>(profile::kControlReader, signal)) {}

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

bool NodeLink::flush_status(std::chrono::steady_clock::time_point deadline) const {
  return status_->wait_for_acknowledgments(deadline);
}

bool NodeLink::take_commands(const std::function<void(std::uint64_t id, const std::string& path)>& checkpoint) {
  msg::Roster r;
  while (roster_->take(r)) gate_.take(r);
  bool stop = false;
  msg::Control c;
  while (control_->take(c)) {
    if (c.run() != id_.run) continue;  // a partition pattern could let one in: never obey it
    if (c.command() == "stop") {
      if (!stop_from_) stop_from_ = NodeId{c.run(), c.role(), c.index(), c.incarnation()};
      stop = true;
    }
    if (c.command() == "checkpoint" && checkpoint) checkpoint(c.command_id(), c.path());
  }
  return stop;
}

NodeLoop::NodeLoop(Participant& participant, NodeId id, Signal& signal)
    : participant_(participant), link_(participant, std::move(id), &signal), signal_(signal) {}

bool NodeLoop::handshake_stalled(const NodeWork& work) {
  if (participant_.options().security.empty() || seconds() < next_stall_check_) return false;
  next_stall_check_ = seconds() + 1.0;
  if (seconds() < static_cast<double>(kHandshakeStallAfter.count()) || work.state() != "starting") return false;
  const std::vector<std::string> open = participant_.stalled_handshakes(kHandshakeStallAfter);
  if (open.empty()) return false;
  std::string names;
  for (const auto& n : open) names += (names.empty() ? "" : ", ") + n;
  log::error() << "DDS Security: the handshake with " << names << " has been open for over "
               << kHandshakeStallAfter.count() << " s and this process is still starting (Fast DDS 2.9 "
               << "stalls so now and then): exiting with code " << kExitHandshakeStalled
               << " to be restarted with a new participant";
  return true;
}

void NodeLoop::fill(NodeWork& work, msg::Status& s) const {
  work.fill_status(s);
  if (!checkpointed_) return;
  Metrics c = wire::counters_of(s);
  c.push_back({"checkpoint.id", static_cast<double>(checkpoint_id_)});
  c.push_back({"checkpoint.ok", checkpoint_ok_ ? 1.0 : 0.0});
  wire::set_counters(c, s);
}

bool NodeLoop::stop_pending() {
  if (core::stop_requested()) return true;
  const bool stop = link_.take_commands(
      [this](std::uint64_t id, const std::string& path) { deferred_checkpoints_.emplace_back(id, path); });
  if (stop) core::request_stop();  // run()'s loop ends; link_.stop_from() says who
  return stop;
}

int NodeLoop::run(NodeWork& work) {
  using Clock = std::chrono::steady_clock;
  const auto checkpoint = [&](std::uint64_t id, const std::string& path) {
    const std::string why = work.checkpoint(path);
    if (!why.empty()) log::error() << "checkpoint " << id << " to '" << path << "' not written: " << why;
    checkpoint_id_ = id;
    checkpoint_ok_ = why.empty();
    checkpointed_ = true;
  };
  // Checkpoints stop_pending() took while a step waited (or that came with a stop).
  const auto deferred = [&] {
    for (const auto& [id, path] : std::exchange(deferred_checkpoints_, {})) checkpoint(id, path);
  };
  const auto fill_all = [&](msg::Status& s) { fill(work, s); };
  std::uint64_t seen = 0;
  link_.heartbeat(work.state(), fill_all, true);
  while (!core::stop_requested()) {
    const bool was = checkpointed_;
    const std::uint64_t last = checkpoint_id_;
    deferred();
    if (link_.take_commands(checkpoint)) break;
    if (checkpointed_ != was || checkpoint_id_ != last) link_.heartbeat(work.state(), fill_all, true);  // news at once
    const bool busy = work.step();
    link_.heartbeat(work.state(), fill_all);
    if (handshake_stalled(work)) return kExitHandshakeStalled;
    if (busy) continue;
    const auto from = Clock::now();
    signal_.wait_until(seen, std::min(from + std::chrono::milliseconds(50), work.wake_by()));
    waited_ += std::chrono::duration<double>(Clock::now() - from).count();
  }
  deferred();  // the control tool waits for their outcome
  if (link_.stop_from()) {
    cause_.kind = StopCause::kControl;
    cause_.by = *link_.stop_from();
  } else {
    cause_.kind = StopCause::kSignal;
    cause_.signal = core::stop_signal();
  }
  log::info() << "stopping: " << cause_.describe();
  work.finish();
  // The last Status says why, after the role's own counters.
  link_.heartbeat("stopping", [&](msg::Status& s) {
    work.fill_status(s);
    Metrics c = wire::counters_of(s);
    cause_.add_counters(c);
    wire::set_counters(c, s);
  }, true);
  // The launcher reads who stopped this process from that Status: it must arrive before the
  // participant goes. Bounded, as a dead launcher acknowledges nothing.
  link_.flush_status(Clock::now() + std::chrono::seconds(1));
  return 0;
}

}  // namespace ddsrl::core::dds
