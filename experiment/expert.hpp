// The imitation learners' expert: a reference controller of the evaluation layer (zero, lqr,
// demo, ilqr, mpc) or a saved policy of the same environment. `ddsrl imitate` uses it in one
// process (experiment/imitate.cpp); through the fleet, the actor's "imitation" behaviour gets
// an actor::ExpertFactory from here (experiment/roles.cpp), since the actor layer knows no
// controller.
#pragma once

#include <string>
#include <vector>

#include "actor/behaviour.hpp"
#include "core/acting_spec.hpp"
#include "envs/env.hpp"
#include "evaluation/episodes.hpp"

namespace ddsrl::experiment {

struct ExpertSpec {
  std::string config_path;  // named in errors
  std::string key = "imitation.expert";  // likewise
  std::string env_id;
  std::vector<std::string> env_options;  // key=value
  std::string expert;                    // a controller name or a policy file
  int horizon = 0;                       // ilqr, mpc
  bool warm_start = false;               // mpc
};

// The spec of an acting spec's expert in a run of env_id.
ExpertSpec expert_spec(const std::string& config_path, const std::string& env_id,
                       const std::vector<std::string>& env_options, const core::ActingSpec& acting);

// The expert acting on `env` (an instance of spec.env_id it may read the state of; it must
// outlive the expert). Throws core::ConfigError naming the file and key: an unknown controller,
// one the environment has not, a policy file that cannot be read or is another environment's.
evaluation::ActFn make_expert(const ExpertSpec& spec, envs::Env& env);

// One expert per call, each on a private instance of the environment into which the state of
// the environment it labels is copied before every label (Env::set_state), so a controller that
// reads the state (lqr, ilqr, mpc) sees the actor's env without holding it. Builds one expert
// here first, so that a bad one throws core::ConfigError now, before any actor starts.
actor::ExpertFactory expert_factory(const ExpertSpec& spec);

}  // namespace ddsrl::experiment
