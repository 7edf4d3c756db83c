#include "bench/transport_chunks.hpp"

#include "envs/env_options.hpp"
#include "envs/registry.hpp"

namespace ddsrl::bench {

ChunkSource::ChunkSource(const experiment::RunConfig& c, int envs, int chunk_steps, std::string run, std::uint32_t index)
    : chunk_steps_(chunk_steps), run_(std::move(run)), index_(index), rng_(1000003ULL * index + 17) {
  for (int i = 0; i < envs; ++i) {
    envs_.push_back(envs::make_env(c.env_id, envs::EnvOptions::parse(c.env_id, c.env_options)));
  }
  const envs::EnvSpec& spec = envs_.front()->spec();
  obs_dim_ = spec.observation_space.flat_size();
  discrete_ = spec.action_space.is_discrete();
  action_dim_ = spec.action_space.flat_size();
  num_actions_ = spec.action_space.n;
  low_ = spec.action_space.low;
  high_ = spec.action_space.high;
  next_obs_.resize(static_cast<std::size_t>(obs_dim_));
  action_.resize(static_cast<std::size_t>(action_dim_));
  for (int i = 0; i < envs; ++i) {
    obs_.emplace_back(static_cast<std::size_t>(obs_dim_));
    envs_[static_cast<std::size_t>(i)]->reset(1000ULL * index + static_cast<std::uint64_t>(i), obs_.back());
  }
}

void ChunkSource::next(msg::Experience& c) {
  c.run(run_);
  c.role("actor");
  c.index(index_);
  c.incarnation(1);
  c.obs_dim(static_cast<std::uint32_t>(obs_dim_));
  c.action_dim(static_cast<std::uint32_t>(action_dim_));
  c.envs(static_cast<std::uint32_t>(envs_.size()));
  c.steps(0);
  c.resend(0);
  c.env_index().clear();
  c.obs().clear();
  c.next_obs().clear();
  c.action().clear();
  c.reward().clear();
  c.terminated().clear();
  c.truncated().clear();
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  for (int t = 0; t < chunk_steps_; ++t) {
    for (std::size_t i = 0; i < envs_.size(); ++i) {
      envs::Env& env = *envs_[i];
      envs::Action a;
      if (discrete_) {
        a = envs::Action::discrete(static_cast<std::int64_t>(rng_() % static_cast<std::uint64_t>(num_actions_)));
        action_[0] = static_cast<float>(a.index);
      } else {
        for (int j = 0; j < action_dim_; ++j) {
          action_[static_cast<std::size_t>(j)] = low_[static_cast<std::size_t>(j)] +
              unit(rng_) * (high_[static_cast<std::size_t>(j)] - low_[static_cast<std::size_t>(j)]);
        }
        a = envs::Action::continuous(action_);
      }
      const envs::StepResult r = env.step(a, next_obs_);
      c.env_index().push_back(static_cast<std::uint32_t>(i));
      c.obs().insert(c.obs().end(), obs_[i].begin(), obs_[i].end());
      c.action().insert(c.action().end(), action_.begin(), action_.end());
      c.reward().push_back(static_cast<float>(r.reward));
      c.next_obs().insert(c.next_obs().end(), next_obs_.begin(), next_obs_.end());
      c.terminated().push_back(r.terminated);
      c.truncated().push_back(r.truncated);
      if (r.terminated || r.truncated) {
        env.reset(obs_[i]);
      } else {
        obs_[i] = next_obs_;
      }
    }
  }
}

}  // namespace ddsrl::bench
