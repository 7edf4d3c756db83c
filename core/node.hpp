// What every fleet process (replay, learner, actor, launcher) shares: who it is on the wire,
// its stop flag, and its link to the launcher (Status heartbeats out, Control commands in).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "core/dds/participant.hpp"

namespace ddsrl::core {

// The sender fields of every wire message (DESIGN.md, "Wire types").
struct NodeId {
  std::string run;
  std::string role;
  std::uint32_t index = 0;
  std::uint32_t incarnation = 0;  // the launcher numbers restarts; by hand, any changing number
};

template <class Message>
void stamp(const NodeId& id, Message& m) {
  m.run(id.run);
  m.role(id.role);
  m.index(id.index);
  m.incarnation(id.incarnation);
}

// SIGINT and SIGTERM set the process's stop flag (async-signal-safe); loops poll it.
void install_stop_handlers();
bool stop_requested();
void request_stop();

// Status heartbeats and Control commands of one process. Not thread-safe.
class NodeLink {
 public:
  // `participant` must outlive the link; `signal` (may be null) wakes the caller's loop when a
  // Control command arrives.
  NodeLink(dds::Participant& participant, NodeId id, dds::Signal* signal);

  const NodeId& id() const { return id_; }
  double seconds() const;

  // Publishes a Status filled by `fill` (after the identity, sequence number, state and clock
  // are set) when half a second has passed since the last one, when the state changed, or
  // at once with `force`.
  void heartbeat(const std::string& state, const std::function<void(msg::Status&)>& fill, bool force = false);

  // Takes every pending Control command of this run (other runs' cannot arrive: the
  // partition keeps them out): calls `checkpoint(path)` for each "checkpoint" (when given) and
  // returns true when a "stop" was among them.
  bool take_commands(const std::function<void(const std::string& path)>& checkpoint = nullptr);

 private:
  NodeId id_;
  std::unique_ptr<dds::Writer<msg::Status>> status_;
  std::unique_ptr<dds::Reader<msg::Control>> control_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now(), last_{};
  std::uint64_t sequence_ = 0;
  std::string last_state_;
};

}  // namespace ddsrl::core
