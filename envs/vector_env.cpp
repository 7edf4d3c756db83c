#include "envs/vector_env.hpp"

namespace ddsrl::envs {

VectorEnv::VectorEnv(EnvSpec spec, int size)
    : spec_(std::move(spec)),
      size_(size),
      obs_dim_(spec_.observation_space.flat_size()),
      action_dim_(spec_.action_space.flat_size()) {
  const auto k = static_cast<std::size_t>(size_);
  const auto d = static_cast<std::size_t>(obs_dim_);
  obs_.assign(k * d, 0.0f);
  final_obs_.assign(k * d, 0.0f);
  rewards_.assign(k, 0.0f);
  terminated_.assign(k, 0);
  truncated_.assign(k, 0);
  running_return_.assign(k, 0.0);
  episode_return_.assign(k, 0.0);
  running_length_.assign(k, 0);
  episode_length_.assign(k, 0);
}

}  // namespace ddsrl::envs
