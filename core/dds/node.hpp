// What every fleet process (replay, learner, actor, launcher) shares: who it is on the wire,
// its link to the launcher (Status heartbeats out, Control commands in) and the loop the
// replay, learner and actor processes plug their work into.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/metrics.hpp"
#include "core/dds/identity_gate.hpp"
#include "core/dds/participant.hpp"

namespace ddsrl::core::dds {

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

// Why a process stopped: a "stop" Control (and who sent it) or a signal. A process's last
// Status (state "stopping") says it in its counters, so that whoever watches the run (the
// launcher, `ddsrl top`) can tell a requested stop from a failure:
//   stop.signal = 15                                         (SIGTERM, SIGINT: 2)
//   stop.from.<role>.index = 0, stop.from.<role>.incarnation = 4242   (a Control's sender)
struct StopCause {
  enum Kind { kNone, kControl, kSignal } kind = kNone;
  NodeId by;       // kControl: the sender's run, role, index and incarnation
  int signal = 0;  // kSignal

  // "a stop Control from control-0 (incarnation 4242)", "signal 15 (SIGTERM)", "".
  std::string describe() const;
  // Appends the counters above (nothing for kNone).
  void add_counters(Metrics& counters) const;
  // The cause the counters of a Status say, or nullopt when they say none.
  static std::optional<StopCause> from_counters(const Metrics& counters);
};

// Status heartbeats and Control commands of one process. Not thread-safe.
class NodeLink {
 public:
  // `participant` must outlive the link; `signal` (may be null) wakes the caller's loop when a
  // Control command arrives.
  NodeLink(Participant& participant, NodeId id, Signal* signal);

  const NodeId& id() const { return id_; }
  double seconds() const;

  // Publishes a Status filled by `fill` (after the identity, sequence number, state and clock
  // are set) when half a second has passed since the last one, when the state changed, or
  // at once with `force`. `fill` runs only when a Status goes out.
  void heartbeat(const std::string& state, const std::function<void(msg::Status&)>& fill, bool force = false);
  // Waits (until `deadline`) for every reader to acknowledge the Status written last: a
  // process's last words die with its writer otherwise. Returns whether they were.
  bool flush_status(std::chrono::steady_clock::time_point deadline) const;

  // Takes every pending Control command of this run (another run's name is ignored: the
  // partition keeps them out, and the name must match exactly too): calls
  // `checkpoint(command_id, path)` for each "checkpoint" (when given) and returns true when a
  // "stop" was among them. Takes the launcher's Roster into gate() as well.
  bool take_commands(const std::function<void(std::uint64_t id, const std::string& path)>& checkpoint = nullptr);
  // The sender of the first "stop" take_commands saw (nullopt before one).
  const std::optional<NodeId>& stop_from() const { return stop_from_; }
  // Who may speak for which role and index of the run (core/dds/identity_gate.hpp).
  IdentityGate& gate() { return gate_; }

 private:
  NodeId id_;
  std::optional<NodeId> stop_from_;
  IdentityGate gate_;
  std::unique_ptr<Writer<msg::Status>> status_;
  std::unique_ptr<Reader<msg::Control>> control_;
  std::unique_ptr<Reader<msg::Roster>> roster_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now(), last_{};
  std::uint64_t sequence_ = 0;
  std::string last_state_;
};

// What a role process plugs into NodeLoop.
class NodeWork {
 public:
  virtual ~NodeWork() = default;
  // Does what can be done now without blocking for long (a write that waits for a slow reader
  // gives up after about 200 ms and is retried on the next step). Returns true when more work
  // is ready at once, false to let the loop sleep until data arrives (at most 50 ms).
  virtual bool step() = 0;
  // When the loop must run step() again even if no data arrives (work that is due by then,
  // such as a message held back by a rate bound); the loop sleeps until the earlier of this
  // and 50 ms. Default: no such work.
  virtual std::chrono::steady_clock::time_point wake_by() const { return std::chrono::steady_clock::time_point::max(); }
  // The state heartbeats report: "starting" until the role can do its job, then "ready".
  virtual std::string state() const = 0;
  // The role's part of a heartbeat (counters, env steps, returns, versions).
  virtual void fill_status(msg::Status& status) = 0;
  // A "checkpoint" Control command: writes the role's state under `path` (confined by the
  // role to its run folder) and returns "" when written, else why not. Roles that keep nothing
  // return "". Heartbeats then report checkpoint.id and checkpoint.ok (1 written, 0 not), so
  // that `ddsrl control checkpoint` reports success only once it is on disk.
  virtual std::string checkpoint(const std::string& path) {
    (void)path;
    return "";
  }
  // Once the loop is over (a stop): last words, e.g. the learner's final Parameters.
  virtual void finish() {}
};

// The loop of every role process: take Control commands, do a step of work, heartbeat when
// due, sleep on the readers' Signal when there is nothing to do; until core::stop_requested()
// or a "stop" Control. Not thread-safe.
class NodeLoop {
 public:
  // `participant` and `signal` (the one the role's readers notify) must outlive the loop.
  NodeLoop(Participant& participant, NodeId id, Signal& signal);

  // Runs `work` as above, then calls work.finish() and sends a forced "stopping" heartbeat
  // whose counters say why (StopCause). Returns 0. Exceptions from the work propagate.
  //
  // One exception to that: a secured process still "starting" after kHandshakeStallAfter
  // while a handshake with a peer has been open that long (Participant::stalled_handshakes:
  // Fast DDS 2.9's handshake stall) returns kExitHandshakeStalled at once, without finish():
  // it never started, and only a new participant gets out of the stall, so the launcher
  // restarts it (any exit but 0 is a death to it). Nothing else can cause it: a process whose
  // peers all authenticated, or failed to, stays however long it starts.
  int run(NodeWork& work);
  static constexpr int kExitHandshakeStalled = 75;  // EX_TEMPFAIL
  // A handshake here ends within about 2 s or never (README "Security": of 285 handshakes in 6
  // secured fleets, 2 at a time on 2 cores, 278 ended, p50 0.18 s, longest 2.06 s, the 2 s
  // ones after Fast DDS's resend; 7 never did); 8 s leaves room for three resends under load.
  static constexpr std::chrono::seconds kHandshakeStallAfter{8};
  // Why run() ended (kNone while it runs).
  const StopCause& stop_cause() const { return cause_; }

  // Sends `work`'s Status if one is due, as run() does between steps: for work that blocks
  // inside step() longer than a heartbeat period (a learner waiting in its group's round for a
  // member that is alive but still gathering its data), so that the launcher does not take it
  // for a stalled process. Call from the thread that runs run().
  void heartbeat(NodeWork& work) { link_.heartbeat(work.state(), [&](msg::Status& s) { fill(work, s); }); }
  // For the same work: whether it should stop now, as run() would between steps (a signal,
  // or a "stop" Control, taken here: run() then ends with that cause once step() returns).
  // Checkpoint commands taken with it are carried out by run() after step() returns (before
  // finish() when it stops), never in the middle of a step. Call from the thread that runs run().
  bool stop_pending();

  const NodeId& id() const { return link_.id(); }
  // Seconds since the loop was made.
  double seconds() const { return link_.seconds(); }
  // Who may speak for which role and index of the run.
  IdentityGate& gate() { return link_.gate(); }
  // Seconds the loop has slept waiting for data so far (a role's idle fraction).
  double seconds_waited() const { return waited_; }

 private:
  // Whether run() should give up on this participant (above).
  bool handshake_stalled(const NodeWork& work);
  // The role's counters, and the outcome of the last checkpoint command.
  void fill(NodeWork& work, msg::Status& s) const;

  Participant& participant_;
  NodeLink link_;
  Signal& signal_;
  double waited_ = 0;
  double next_stall_check_ = 0;
  StopCause cause_;
  std::uint64_t checkpoint_id_ = 0;
  bool checkpoint_ok_ = false, checkpointed_ = false;
  std::vector<std::pair<std::uint64_t, std::string>> deferred_checkpoints_;  // by stop_pending()
};

}  // namespace ddsrl::core::dds
