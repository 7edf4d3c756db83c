// The environments ddsrl knows, by Gymnasium-style id ("CartPole-v1").
//
// make_env() and make_vector_env() are the only way the rest of ddsrl builds environments, so
// an id or an option is validated in one place. Both are thread-safe (the table is immutable).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "envs/env.hpp"
#include "envs/env_options.hpp"
#include "envs/vector_env.hpp"

namespace ddsrl::envs {

struct EnvInfo {
  std::string id;
  std::string summary;  // one line for `ddsrl env list`
};

// All registered environments, in a fixed order.
const std::vector<EnvInfo>& registered_envs();

// Builds environment `id` with `options`. Throws EnvError for an unknown id (listing the valid
// ids), an unknown option (listing the valid options) or a bad option value.
std::unique_ptr<Env> make_env(const std::string& id, EnvOptions options = {});

// Builds K >= 1 environments `id`, all with the same options, behind one VectorEnv. Throws as
// make_env() does, and for K < 1. Call reset() before the first step.
std::unique_ptr<VectorEnv> make_vector_env(const std::string& id, int k, EnvOptions options = {});

}  // namespace ddsrl::envs
