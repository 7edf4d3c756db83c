// One run folder as `ddsrl report` reads it (the layout of experiment/run_folder.hpp): its
// metrics.csv (required), evaluations.csv and learner_metrics.csv (when there), summary.json
// (absent while the run is going) and config.yaml (the environment, the algorithm, the seed,
// and what the runs of one group have in common).
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "report/csv.hpp"

namespace ddsrl::report {

struct RunData {
  std::string dir;   // as given
  std::string name;  // the folder's name
  std::string env, algorithm;
  std::string seed;       // "" when the config does not say
  std::string command;    // "launch" (it has launcher.log), "train" (train.log), or ""
  std::string group_key;  // the command and the resolved config without its seed: runs alike but for the seed share it
  nlohmann::json summary;  // summary.json's "summary", or null
  CsvTable metrics;
  std::optional<CsvTable> evaluations;
  // learner_metrics.csv by metric name: (env_steps, value) and (seconds, value) in file order.
  struct Metric {
    std::vector<double> seconds, env_steps, value;
  };
  std::map<std::string, Metric> learner;

  // A column of metrics.csv, or all-NaN when the folder has no such column (an older layout).
  std::vector<double> column(const std::string& name) const;
};

// Reads a run folder. Throws std::runtime_error (CsvError among them) naming the file: no
// folder, no metrics.csv, a malformed CSV, JSON or YAML file.
RunData load_run(const std::string& dir);
// The files of a run folder load_run() reads, and the others a run writes: what a report must
// never write over, present or not.
inline constexpr const char* kRunFiles[] = {"metrics.csv", "evaluations.csv", "learner_metrics.csv", "summary.json",
                                            "config.yaml", "run.json",        "status.json",         "policy.bin"};

}  // namespace ddsrl::report
