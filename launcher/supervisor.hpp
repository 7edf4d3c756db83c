// The launcher's child processes: one `ddsrl <role>` per replay, learner and actor, started
// with the run's arguments, watched, restarted and stopped. A process that dies (or is killed
// for a stall) is restarted as a new incarnation after a backoff: 0.5 s when it had lived 10 s
// or more, doubling with each quick death up to 8 s; after kMaxQuickDeaths quick deaths in a
// row the supervisor gives up on it (a config or environment that cannot run) and reports it.
// A replay or learner that exits 0 stopped on request and is reported, not restarted. Not
// thread-safe: one thread (the launcher's loop) calls everything; fork() happens on it, so
// PR_SET_PDEATHSIG ties the children to the process's life.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "launcher/child_process.hpp"

namespace ddsrl::launcher {

// One role process of the run.
struct Proc {
  std::string role;
  std::uint32_t index = 0, incarnation = 0;
  std::unique_ptr<ChildProcess> child;
  std::string log;
  int restarts = 0, quick_deaths = 0;
  bool count_when_restarted = false;  // the pending restart follows an exit 0 (see reap())
  std::chrono::steady_clock::time_point started, restart_at;
  bool waiting_restart = false, given_up = false;
  bool killed = false;  // kill_stalled() has sent this life its SIGKILL (it runs until reaped)

  // "replay", "learner" or "actor 3": how messages name it.
  std::string name() const { return role + (role == "actor" ? " " + std::to_string(index) : ""); }
  // "replay-0", "actor-3": how status.json and logs name it.
  std::string key() const { return role + "-" + std::to_string(index); }
  bool running() const { return child && child->running(); }
};

class Supervisor {
 public:
  static constexpr int kMaxQuickDeaths = 6;

  // Children run `exe <role> <role_args...> <extra_args(proc)...> --index I --incarnation N`;
  // their logs go to `run_dir`/<role>[-<index>].log. `extra_args` (may be empty) adds what
  // depends on the moment of a (re)start, e.g. the learner's lowest version.
  Supervisor(std::string exe, std::vector<std::string> role_args, std::string run_dir,
             std::function<std::vector<std::string>(const Proc&)> extra_args = nullptr);

  // Incarnations start at `first` (a resumed run continues past the last run's).
  void set_first_incarnation(std::uint32_t first) { first_incarnation_ = first; }

  // Starts one process of `role` (index within the role) and keeps it.
  void start(const std::string& role, std::uint32_t index);

  // What reap() saw.
  struct Event {
    // kExited: a replay or learner that exited 0 (on request); kGaveUp: too many quick deaths.
    enum Kind { kRestarting, kRestarted, kExited, kGaveUp } kind;
    const Proc* proc;
    std::string how;  // "exited with 1", "killed by signal 9"
    double backoff = 0;  // seconds, for kRestarting
  };
  // Reaps exited children: they are scheduled for restart (kRestarting), due restarts are
  // started (kRestarted); see above for kExited and kGaveUp (not restarted).
  std::vector<Event> reap();
  // Kills a process that stopped answering (SIGKILL; reap() then restarts it). Once per life:
  // until reap() sees it dead it is still running(), and a second kill would be counted as a
  // second stall. Returns whether it sent the kill now.
  bool kill_stalled(Proc& proc);

  // Stops every child: waits up to 2 s for them to obey the stop the caller already sent,
  // then SIGTERM, then SIGKILL after 3.5 s; calls `meanwhile` (which should wait a little,
  // e.g. on a DDS signal) between checks. Returns when every child is gone.
  void stop_all(const std::function<void()>& meanwhile);
  // SIGTERM to every child at once (snapshot and exit), SIGKILL after 10 s for whoever is left;
  // returns when every child is gone.
  void terminate_all(const std::function<void()>& meanwhile);

  const std::vector<std::unique_ptr<Proc>>& procs() const { return procs_; }
  const Proc* find(const std::string& role, std::uint32_t index) const;
  std::set<pid_t> running_pids() const;
  int restarts() const { return restarts_; }
  int restarts(const std::string& role) const;
  int running(const std::string& role) const;

 private:
  void spawn(Proc& p);

  std::string exe_;
  std::vector<std::string> role_args_;
  std::string run_dir_;
  std::function<std::vector<std::string>(const Proc&)> extra_args_;
  std::vector<std::unique_ptr<Proc>> procs_;
  int restarts_ = 0;
  std::uint32_t first_incarnation_ = 0;
};

}  // namespace ddsrl::launcher
