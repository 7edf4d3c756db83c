#include "experiment/expert.hpp"

#include <algorithm>
#include <memory>

#include "core/config.hpp"
#include "core/policy_file.hpp"
#include "envs/registry.hpp"
#include "evaluation/controllers.hpp"
#include "evaluation/evaluate.hpp"

namespace ddsrl::experiment {

ExpertSpec expert_spec(const std::string& config_path, const std::string& env_id,
                       const std::vector<std::string>& env_options, const core::ActingSpec& acting) {
  ExpertSpec s;
  s.config_path = config_path;
  s.env_id = env_id;
  s.env_options = env_options;
  s.expert = acting.expert;
  s.horizon = acting.expert_horizon;
  s.warm_start = acting.expert_warm_start;
  return s;
}

evaluation::ActFn make_expert(const ExpertSpec& c, envs::Env& env) {
  const std::string where = c.config_path + ": " + c.key + ": ";
  const std::vector<std::string>& names = evaluation::controller_names();
  if (std::find(names.begin(), names.end(), c.expert) != names.end()) {
    try {
      return evaluation::make_controller(c.expert, env, {c.env_id, c.env_options, c.horizon, c.warm_start}).act;
    } catch (const std::exception& e) {
      throw core::ConfigError(where + e.what());
    }
  }
  core::PolicyFile file;
  try {
    file = core::read_policy_file(c.expert);
  } catch (const std::exception& e) {
    throw core::ConfigError(where + e.what());
  }
  const std::string env_id = file.metadata.value("env", std::string());
  if (env_id != c.env_id) {
    throw core::ConfigError(where + c.expert + " is a policy for '" + env_id + "', not " + c.env_id);
  }
  std::shared_ptr<core::Model> model(std::move(file.model));
  if (model->layout().obs_dim != env.spec().observation_space.flat_size()) {
    throw core::ConfigError(where + c.expert + " takes observations of " + std::to_string(model->layout().obs_dim) +
                            " values, " + c.env_id + " gives " + std::to_string(env.spec().observation_space.flat_size()));
  }
  evaluation::ActFn act = evaluation::deterministic_policy(*model);
  return [model, act](std::span<const float> obs, std::int64_t& d, std::vector<float>& u) { act(obs, d, u); };
}

actor::ExpertFactory expert_factory(const ExpertSpec& spec) {
  auto make = [spec]() -> actor::Expert {
    std::shared_ptr<envs::Env> mirror;
    try {
      mirror = envs::make_env(spec.env_id, envs::EnvOptions::parse(spec.env_id, spec.env_options));
    } catch (const envs::EnvError& e) {
      throw core::ConfigError(spec.config_path + ": " + e.what());
    }
    evaluation::ActFn act = make_expert(spec, *mirror);
    return [mirror, act](const envs::Env& env, std::span<const float> obs, std::int64_t& d, std::vector<float>& u) {
      const std::vector<double> state = env.state();
      mirror->set_state(state);
      act(obs, d, u);
    };
  };
  make();  // a bad expert fails here
  return make;
}

}  // namespace ddsrl::experiment
