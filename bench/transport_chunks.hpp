// The experience chunks `ddsrl bench transport` publishes: what an off-policy actor of a run
// config would send (its env, its envs per actor, fleet.chunk_steps vector steps per chunk,
// raw steps with the true next observation), from the real environment stepped with uniformly
// random actions instead of a policy, so the replay's validation and n-step streams see the
// data a fleet gives them without the cost of inference in the writer.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "envs/env.hpp"
#include "experiment/run_config.hpp"
#include "idl/ddsrl.h"

namespace ddsrl::bench {

class ChunkSource {
 public:
  // `chunk_steps` vector steps of `envs` environments per chunk, as actor `index` of `run`.
  // Throws core::ConfigError or envs::EnvError for a config whose env cannot be made.
  ChunkSource(const experiment::RunConfig& c, int envs, int chunk_steps, std::string run, std::uint32_t index);

  // Fills `out` with the next chunk (header: role "actor", this index, incarnation 1; the
  // caller numbers the chunks). Reuses the arrays' capacity.
  void next(msg::Experience& out);

 private:
  std::vector<std::unique_ptr<envs::Env>> envs_;
  int chunk_steps_;
  std::string run_;
  std::uint32_t index_;
  int obs_dim_, action_dim_;
  bool discrete_;
  int num_actions_;
  std::vector<float> low_, high_;
  std::vector<std::vector<float>> obs_;  // each env's current observation
  std::vector<float> next_obs_, action_;
  std::mt19937_64 rng_;
};

}  // namespace ddsrl::bench
