#include "fleet/policies.hpp"

#include <fstream>
#include <memory>
#include <random>

#include "core/checkpoint.hpp"
#include "core/config.hpp"
#include "envs/registry.hpp"
#include "learner/dqn.hpp"

namespace ddsrl::fleet {

EpisodeStats evaluate(const MakeAct& make_act, const std::string& env_id, const std::vector<std::string>& options,
                      int episodes, std::uint64_t seed) {
  auto env = envs::make_env(env_id, envs::EnvOptions::parse(env_id, options));
  return run_episodes(*env, make_act(*env), episodes, 1'000'003ULL * (seed + 1));
}

ActFn greedy(core::ActorCritic& policy) {
  auto rng = std::make_shared<std::mt19937_64>(0);
  return [&policy, rng](std::span<const float> obs, std::int64_t& discrete, std::vector<float>& continuous) {
    std::vector<int> d;
    Eigen::MatrixXf c, normalized;
    Eigen::VectorXf log_prob, value;
    policy.normalizer().normalize(Eigen::Map<const Eigen::MatrixXf>(obs.data(), static_cast<Eigen::Index>(obs.size()), 1),
                                  normalized);
    policy.act(normalized, *rng, true, d, c, log_prob, value);
    if (!d.empty()) discrete = d[0];
    continuous.assign(c.data(), c.data() + c.size());
  };
}

ActFn greedy(const core::nn::Mlp<float>& q, bool dueling, std::vector<float> scale, std::vector<float> offset) {
  auto cache = std::make_shared<core::nn::Mlp<float>::Cache>();
  return [&q, dueling, cache, scale, offset](std::span<const float> obs, std::int64_t& discrete, std::vector<float>&) {
    Eigen::MatrixXf values, x = Eigen::Map<const Eigen::MatrixXf>(obs.data(), static_cast<Eigen::Index>(obs.size()), 1);
    for (std::size_t j = 0; j < scale.size(); ++j) x(static_cast<Eigen::Index>(j), 0) = x(static_cast<Eigen::Index>(j), 0) * scale[j] + offset[j];
    learner::Dqn::q_values(q, dueling, x, *cache, values);
    Eigen::Index best = 0;
    values.col(0).maxCoeff(&best);
    discrete = best;
  };
}

nlohmann::json policy_metadata(const RunConfig& c, long env_steps) {
  return {{"env", c.env_id}, {"env_options", c.env_options}, {"algorithm", c.algorithm}, {"env_steps", env_steps},
          {"dueling", c.dqn.dueling}};
}

void write_policy(const std::string& path, const nlohmann::json& meta, const std::function<void(std::ostream&)>& payload) {
  std::ofstream file(path, std::ios::binary);
  core::write_checkpoint_header(file, meta.dump());
  payload(file);
  if (!file) throw std::runtime_error(path + ": could not write the policy");
}

void obs_box_transform(const RunConfig& c, const envs::Space& box, const std::string& config_path,
                       std::vector<float>& scale, std::vector<float>& offset) {
  scale.clear();
  offset.clear();
  if (!c.scale_obs) return;
  for (std::size_t j = 0; j < box.low.size(); ++j) {
    const double lo = box.low[j], hi = box.high[j];
    if (!(hi - lo < 1e30)) {
      throw core::ConfigError(config_path + ": dqn.scale_obs needs a bounded observation space; dimension " +
                              std::to_string(j) + " of " + c.env_id + " is unbounded");
    }
    scale.push_back(static_cast<float>(2.0 / (hi - lo)));
    offset.push_back(static_cast<float>(-(hi + lo) / (hi - lo)));
  }
}

}  // namespace ddsrl::fleet
