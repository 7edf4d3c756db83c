// `ddsrl train`: the learning components composed in one process, no DDS in between: a
// behaviour stepping the run's environments, for transitions the replay's n-step ingest and
// table under its rate limiter, and the algorithm's learner. It is the reference the fleet
// must match and how algorithms are debugged.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "experiment/run_config.hpp"

namespace ddsrl::experiment {

struct TrainOptions {
  std::string out;      // write the final policy here too (empty: nowhere)
  bool quiet = false;   // no progress line on stderr
  std::string run_dir;  // the run folder (experiment/run_folder.hpp), as `ddsrl launch` writes it; empty: none
  bool overwrite = false;  // replace a run that run_dir holds already (otherwise: refused)
};

// Trains until the config's stopping rule: stop.env_steps, stop.seconds, or as soon as the
// full evaluation (every eval.every env steps) reaches stop.target_return. Returns the summary:
// env, algorithm, seed, env_steps, wall_seconds, steps_per_second, episodes, updates, stop_reason,
// eval_mean, eval_std, eval_episodes, target_return, target_reached (and run_dir, policy with a
// run folder, which also gets summary.json and policy.bin). Throws core::ConfigError for what the
// environment and the config cannot do together.
nlohmann::json train(const RunConfig& c, const TrainOptions& options);

}  // namespace ddsrl::experiment
