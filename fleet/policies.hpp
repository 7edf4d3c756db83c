// Trained policies as `ddsrl train`, `ddsrl eval` and `ddsrl launch` see them: the greedy
// action function of each model kind, the deterministic evaluation, and policy files.
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "core/nn/mlp.hpp"
#include "core/policy.hpp"
#include "envs/env.hpp"
#include "fleet/episodes.hpp"
#include "fleet/run_config.hpp"

namespace ddsrl::fleet {

// Makes the action function for the evaluation's environment (a controller may read its state).
using MakeAct = std::function<ActFn(envs::Env& env)>;

// A deterministic policy on fresh seeds (never those training used).
EpisodeStats evaluate(const MakeAct& make_act, const std::string& env_id, const std::vector<std::string>& options,
                      int episodes, std::uint64_t seed);

// The mode of an actor-critic's action distribution. `policy` must outlive the function.
ActFn greedy(core::ActorCritic& policy);
// argmax_a Q(s, a), on observations mapped by obs * scale + offset when those are given.
ActFn greedy(const core::nn::Mlp<float>& q, bool dueling, std::vector<float> scale = {}, std::vector<float> offset = {});

// The metadata of a policy file of run config `c` after `env_steps` steps.
nlohmann::json policy_metadata(const RunConfig& c, long env_steps);

// Writes a policy file: the checkpoint header with `meta`, then `payload`. Throws
// std::runtime_error when the file cannot be written.
void write_policy(const std::string& path, const nlohmann::json& meta, const std::function<void(std::ostream&)>& payload);

// DQN's observation map onto [-1, 1] (dqn.scale_obs) for a bounded box; empty vectors when
// scale_obs is off. Throws core::ConfigError naming `config_path` for an unbounded box.
void obs_box_transform(const RunConfig& c, const envs::Space& box, const std::string& config_path,
                       std::vector<float>& scale, std::vector<float>& offset);

}  // namespace ddsrl::fleet
