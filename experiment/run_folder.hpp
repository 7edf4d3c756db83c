// A run's folder, the same for `ddsrl launch` and `ddsrl train` (runs/RUN by default), and
// what `ddsrl report` reads:
//
//   config.yaml           the resolved config (overrides applied), under a comment naming its source
//   metrics.csv           one row a second, the columns of kMetricsColumns (an empty cell: not
//                         known yet or not measured by this command, e.g. replay_size on-policy)
//   evaluations.csv       one row per finished evaluation (kEvaluationColumns)
//   learner_metrics.csv   one row a second per learner metric, long form (kLearnerColumns):
//                         Stable-Baselines3's names, "train/value_loss", "train/updates_per_second"
//   status.json           every process's latest counters, rewritten atomically each second
//   summary.json          how it ended: {"summary": {...}, "processes": {...}}
//   policy.bin            the policy that met the target, or the newest (`ddsrl eval` replays it)
//   run.json              `ddsrl launch`: the run's name, domain, QoS file and source config, so
//                         that `ddsrl launch --resume` continues it
//   snapshots/            `ddsrl launch`: the replay's and the learner's newest snapshots
//   *.log                 one per process: launcher.log, replay.log, learner.log, actor-I.log; train.log
//
// Numbers are written as C's %.10g (integers in full); NaN and unknown values as empty cells.
// Not thread-safe.
#pragma once

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "core/metrics.hpp"

namespace ddsrl::experiment {

inline constexpr const char* kMetricsColumns =
    "seconds,env_steps,steps_per_second,episodes,mean_return_100,eval_mean,policy_version,policy_lag,replay_size,"
    "inserts_per_second,samples_per_second,updates,updates_per_second,actors_running,actor_restarts,replay_steps";
inline constexpr const char* kEvaluationColumns = "seconds,env_steps,policy_version,eval_mean,eval_std,eval_episodes";
inline constexpr const char* kLearnerColumns = "seconds,env_steps,updates,name,value";

// One row of metrics.csv. Rates are over the interval since the previous row (see Rates).
struct MetricsRow {
  double seconds = 0;
  double env_steps = 0;
  double steps_per_second = NAN;
  double episodes = 0;
  double mean_return_100 = NAN;  // of the last 100 finished episodes
  double eval_mean = NAN;        // of the last finished evaluation
  double policy_version = NAN;
  double policy_lag = NAN;
  double replay_size = NAN;
  double inserts_per_second = NAN;
  double samples_per_second = NAN;
  double updates = NAN;
  double updates_per_second = NAN;
  double actors_running = NAN;
  double actor_restarts = NAN;
  double replay_steps = NAN;  // env steps the replay accepted (env_steps: what the actors took)
};

struct EvaluationRow {
  double seconds = 0, env_steps = 0, policy_version = NAN, eval_mean = NAN, eval_std = NAN, eval_episodes = 0;
};

// Rates of cumulative counts: rate("env_steps", 12000, 3.0) is the count's change per second
// since the latest earlier call at least `min_seconds` before (NaN when there is none). A fleet's
// counts arrive in bursts (a Status a second per process), so the launcher measures over half a
// second at least: its last row, taken just after a regular one, would otherwise divide a burst
// by a few milliseconds. One process's counts (train) are exact at any interval.
class Rates {
 public:
  explicit Rates(double min_seconds = 0) : min_seconds_(min_seconds) {}
  double rate(const std::string& name, double count, double seconds);

 private:
  struct Sample {
    double count = 0, seconds = 0;
  };
  struct Anchors {
    Sample latest, before;  // calls kept: each at least min_seconds_ after the one before it
    bool has_before = false;
  };
  double min_seconds_;
  std::map<std::string, Anchors> last_;
};

// A run folder is held by the process that writes it (a launch or a train) for as long as it
// lives: an flock on DIR/.lock, released by the kernel when the process dies, so that a second
// launch (--overwrite, --resume) or train cannot clear or write a live run's files.
class RunFolder {
 public:
  // What a new run does with a folder that holds a run's files already (holds_a_run): refuses
  // it, or clears them first (launch and train, without or with --overwrite). Decided with the
  // lock taken, so that no other writer can start in between.
  enum class Existing { kRefuse, kClear };
  // Creates `dir` (and its parents), takes its lock, deals with an existing run as `existing`
  // says, writes config.yaml (`resolved_yaml` under a comment naming `source_config`) and the
  // CSV headers. Throws std::filesystem::filesystem_error or std::runtime_error (a live process
  // holds the folder: naming it; kRefuse and a run there).
  RunFolder(const std::filesystem::path& dir, const std::string& source_config, const std::string& resolved_yaml,
            Existing existing);
  // An existing run folder, continued (`launch --resume`): its lock taken, config.yaml stays as
  // it is and the CSV files are appended to. Throws std::runtime_error when `dir` holds no run
  // or a live process holds it.
  static std::unique_ptr<RunFolder> reopen(const std::filesystem::path& dir);

  // "" when no live process holds `dir`, else who does ("process 1234").
  static std::string holder(const std::filesystem::path& dir);

  // Whether `dir` holds (the files of) a run: a new run there must be asked for (--overwrite).
  static bool holds_a_run(const std::filesystem::path& dir);

  const std::filesystem::path& dir() const { return dir_; }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  void append_metrics(const MetricsRow& row);
  void append_evaluation(const EvaluationRow& row);
  // The learner metrics among `metrics`: those named with a '/' ("train/approx_kl").
  void append_learner_metrics(double seconds, double env_steps, double updates, const core::Metrics& metrics);
  // Written to a temporary name and renamed, so a reader never sees half a file.
  void write_status(const nlohmann::json& status) const;
  void write_summary(const nlohmann::json& summary) const;

 private:
  std::filesystem::path dir_;
  std::ofstream metrics_, evaluations_, learner_;
  // The folder's lock, a member of its own: closed (released) even when a constructor throws
  // after taking it.
  struct Lock {
    int fd = -1;
    Lock() = default;
    Lock(const Lock&) = delete;
    Lock& operator=(const Lock&) = delete;
    ~Lock();
  } lock_;

  RunFolder() = default;
  void lock();  // throws std::runtime_error naming the holder
  // Removes a run's files from `dir` (what this class and the processes write, nothing else).
  static void clear(const std::filesystem::path& dir);
};

// The last row of `dir`/`file` ("metrics.csv", "evaluations.csv") by column name (empty when
// there is none): where a resumed run continues its counts and clock from.
std::map<std::string, double> last_csv_row(const std::filesystem::path& dir, const std::string& file);

// "runs/<config stem>-<unix time>-<pid>": the default run folder and run name.
std::string default_run_name(const std::string& config);

}  // namespace ddsrl::experiment
