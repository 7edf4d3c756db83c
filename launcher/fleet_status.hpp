// What a run's processes say about themselves in their Status heartbeats, gathered for the
// progress line, metrics.csv and status.json: per process its state, env steps (summed over
// its incarnations), policy version and counters; the returns of finished episodes; and the
// processes of the run that the launcher did not start (guests: started by hand). The
// launcher's own heartbeats (role "launcher") are not counted. Not thread-safe.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <set>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/dds/node.hpp"
#include "core/metrics.hpp"
#include "idl/ddsrl.h"

namespace ddsrl::launcher {

// Counters as JSON: dotted names nest ("chunks_from.3" -> {"chunks_from": {"3": ...}}),
// integral values are integers.
nlohmann::json counters_json(const core::Metrics& counters);

class FleetStatus {
 public:
  // Guests kept at most (Status of roles other than replay, learner and actor are not guests);
  // the statuses of further ones are ignored.
  static constexpr std::size_t kMaxGuests = 256;

  // A process the launcher (re)started as `incarnation`: only heartbeats of that incarnation
  // count from now on; its earlier incarnations' env steps are kept.
  void expect(const std::string& key, std::uint32_t incarnation);
  // A process of the run that runs elsewhere (launch --remote-actors): counted as the
  // launcher's own, from whichever incarnation speaks first; a newer incarnation (it was
  // restarted there) takes over and its predecessors' env steps are kept. Incarnations are
  // process ids, which need not grow: "newer" is "not heard before".
  void expect_remote(const std::string& key);
  // A process that died and will be restarted: not ready until its next incarnation says so.
  void mark_down(const std::string& key);
  // One Status of the run (the partition keeps other runs' out).
  void take(const msg::Status& status);

  // What replay restarts lost, from the replay's counters (of each shard on its own, summed):
  // per restart, the env steps the dead
  // incarnation had accepted (its last Status), what the next one restored from its snapshot
  // (restored_steps) and what its actors re-delivered (redelivered_steps, chunks an earlier one
  // had taken in); shortfall = accepted + carried - restored - redelivered, at least 0 (the last
  // Status is up to half a second old, so re-deliveries may exceed it). When that next
  // incarnation dies too, the shortfall is not lost yet: the actors still keep what they had
  // not resent (nothing durable holds it) and resend it to the one after, where it counts among
  // the re-deliveries. So it is carried into the next death (`carried`) and a death's `lost` is
  // its shortfall only when it is the last one; transitions_lost, their sum, is what the
  // living replay still lacks. (Without the carry, a replay killed twice before its actors had
  // resent everything counted the resend still under way as lost: issue #9.) The replay's
  // missing_steps (chunk numbers never taken in, kept through its snapshots) is the exact
  // figure beside it.
  nlohmann::json replay_recovery_json() const;
  std::uint64_t transitions_lost() const;

  bool ready(const std::string& key) const;
  // The state its last Status reported ("" before one).
  std::string state(const std::string& key) const;
  // When the current incarnation of `key` last sent a Status (or was expected, if it has not).
  std::chrono::steady_clock::time_point last_heard(const std::string& key) const;
  // Whether the incarnation expect() named last has sent a Status yet.
  bool heard_from(const std::string& key) const;
  // Processes claiming a known role and index with an incarnation never expected: duplicates.
  const std::set<std::pair<std::string, std::uint32_t>>& impostors() const { return impostors_; }
  // Counts of a run this one continues (launch --resume): added to env_steps() and episodes().
  void continue_from(std::uint64_t env_steps, std::uint64_t episodes) {
    base_steps_ = env_steps;
    episodes_ += episodes;
  }
  std::uint64_t env_steps() const;  // of every actor, every incarnation
  std::uint64_t episodes() const { return episodes_; }
  // Mean return of the last 100 finished episodes; NaN before the first.
  double mean_return_100() const;
  // A counter of one process, or `fallback` when it has not reported it.
  double counter(const std::string& key, const std::string& name, double fallback = 0) const;
  // A counter summed over the launcher's processes of `role` that reported it (the replay
  // shards' sizes), or `fallback` when none has.
  double sum(const std::string& role, const std::string& name, double fallback = 0) const;
  // The latest counters of one of the launcher's processes (empty before its first Status).
  const core::Metrics& counters(const std::string& key) const;
  // Keys ("actor-0", ...) of the launcher's processes of `role`.
  std::vector<std::string> keys(const std::string& role) const;
  // The learner whose counters speak for the run's training: of a group of learners
  // (fleet.learners), the one coordinating it (its Status says group.coordinator 1), else
  // learner-0.
  std::string lead_learner() const;
  // Why a process stopped, by its last Status ("stopping"), when it said.
  std::optional<core::dds::StopCause> stop_cause(const std::string& key) const;

  // status.json's "processes" (needs the launcher's restart counts: `restarts` by key) and
  // "guests".
  nlohmann::json processes_json(const std::map<std::string, int>& restarts) const;
  nlohmann::json guests_json() const;

 private:
  struct Process {
    std::uint32_t incarnation = 0;
    std::set<std::uint32_t> incarnations;  // every one expected (or, remote, heard) so far
    bool remote = false;
    bool ready = false;
    std::string state;
    std::uint64_t env_steps = 0, earlier_steps = 0, version = 0;
    std::chrono::steady_clock::time_point heard{};
    bool spoke = false;  // the expected incarnation has sent a Status
    core::Metrics counters;
  };
  std::map<std::string, Process> known_;
  std::map<std::string, Process> guests_;
  std::set<std::pair<std::string, std::uint32_t>> impostors_;
  struct ReplayDeath {
    double accepted = 0, restored = 0, redelivered = 0;
    double carried = 0;        // the death before's shortfall, its successor (this dead one) short of it
    bool heard_after = false;  // the next incarnation reported
    double shortfall() const { return std::max(0.0, accepted + carried - restored - redelivered); }
  };
  std::map<std::string, std::vector<ReplayDeath>> replay_deaths_;  // by replay (shard) key
  std::deque<double> recent_;
  std::uint64_t episodes_ = 0, base_steps_ = 0;
};

}  // namespace ddsrl::launcher
