// K environments of one kind stepped together, with automatic reset.
//
// Layout: every per-env array is env-major and contiguous (observation i occupies
// obs()[i*D .. (i+1)*D) for observation dimension D), so a policy can read the whole batch as
// one K x D matrix without copying.
//
// Auto-reset happens in the same step that ends an episode: after step(), obs() holds the
// observation to act on next, which for an env whose episode just ended is the first
// observation of its new episode; final_obs() holds that ended episode's last observation,
// terminated() and truncated() say how it ended (they stay distinguishable: a learner
// bootstraps from final_obs() after truncation and not after termination), and
// episode_return() / episode_length() give its totals. Where an env did not end this step,
// final_obs() holds stale data: read it only where done(i).
//
// step() allocates nothing. A VectorEnv is not thread-safe.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "envs/env.hpp"
#include "envs/random.hpp"

namespace ddsrl::envs {

class VectorEnv {
 public:
  virtual ~VectorEnv() = default;

  const EnvSpec& spec() const { return spec_; }
  int size() const { return size_; }
  int obs_dim() const { return obs_dim_; }

  // Seeds env i from (seed, i) and resets them all.
  virtual void reset(std::uint64_t seed) = 0;
  // Steps env i with actions[i] (a discrete space; K indices). Throws EnvError on a wrong
  // count or an invalid action, leaving the envs before that one stepped.
  virtual void step(std::span<const std::int32_t> actions) = 0;
  // Steps env i with actions[i*A .. (i+1)*A) (a box space of dimension A; K*A floats).
  virtual void step(std::span<const float> actions) = 0;
  // Ends env i's episode now, without a step (a collection that cuts episodes short): it
  // resets, continuing its own random stream, and obs() holds its new first observation; the
  // cut episode's totals are dropped (episode_return() and episode_length() keep the last
  // ended one's). Throws EnvError for i outside [0, K).
  virtual void restart(int i) = 0;

  std::span<const float> obs() const { return obs_; }
  std::span<const float> final_obs() const { return final_obs_; }
  std::span<const float> rewards() const { return rewards_; }
  std::span<const std::uint8_t> terminated() const { return terminated_; }
  std::span<const std::uint8_t> truncated() const { return truncated_; }
  bool done(int i) const { return terminated_[i] != 0 || truncated_[i] != 0; }
  // Valid where done(i) after the last step.
  std::span<const double> episode_return() const { return episode_return_; }
  std::span<const int> episode_length() const { return episode_length_; }

  // Environment i, for inspection (state(), elapsed_steps()); stepping it directly bypasses
  // the bookkeeping above.
  virtual const Env& env(int i) const = 0;

  // The seed env i gets from reset(seed): distinct, well-spread streams per env.
  static std::uint64_t env_seed(std::uint64_t seed, int i) {
    std::uint64_t x = seed ^ (0x632be59bd9b4e019ULL * static_cast<std::uint64_t>(i + 1));
    return splitmix64(x);
  }

 protected:
  VectorEnv(EnvSpec spec, int size);

  EnvSpec spec_;
  int size_;
  int obs_dim_;
  int action_dim_;
  std::vector<float> obs_, final_obs_, rewards_;
  std::vector<std::uint8_t> terminated_, truncated_;
  std::vector<double> running_return_, episode_return_;
  std::vector<int> running_length_, episode_length_;
};

// The one implementation, over a concrete (final) environment class E so that each env's step
// is a direct, inlinable call rather than a virtual one.
template <class E>
class VectorEnvOf final : public VectorEnv {
 public:
  // Takes K >= 1 environments, each its own object with its own generator.
  explicit VectorEnvOf(std::vector<std::unique_ptr<E>> envs)
      : VectorEnv(first_spec(envs), static_cast<int>(envs.size())), envs_(std::move(envs)) {}

  // Builds K environments with `make`.
  static std::unique_ptr<VectorEnvOf> make(int k, const std::function<std::unique_ptr<E>()>& make) {
    if (k < 1) throw EnvError("a vector env needs at least one environment");
    std::vector<std::unique_ptr<E>> envs;
    envs.reserve(static_cast<std::size_t>(k));
    for (int i = 0; i < k; ++i) envs.push_back(make());
    return std::make_unique<VectorEnvOf>(std::move(envs));
  }

  void reset(std::uint64_t seed) override {
    for (int i = 0; i < size_; ++i) {
      envs_[i]->reset(env_seed(seed, i), obs_span(i));
      running_return_[i] = 0.0;
      running_length_[i] = 0;
    }
  }

  void step(std::span<const std::int32_t> actions) override {
    if (!spec_.action_space.is_discrete()) {
      throw EnvError(spec_.id + ": discrete actions given for a " + spec_.action_space.describe() +
                     " action space");
    }
    check_count(actions.size(), static_cast<std::size_t>(size_));
    for (int i = 0; i < size_; ++i) after_step(i, envs_[i]->step(Action::discrete(actions[i]), obs_span(i)));
  }

  void step(std::span<const float> actions) override {
    if (spec_.action_space.is_discrete()) {
      throw EnvError(spec_.id + ": continuous actions given for a Discrete action space");
    }
    check_count(actions.size(), static_cast<std::size_t>(size_) * action_dim_);
    for (int i = 0; i < size_; ++i) {
      const Action a = Action::continuous(actions.subspan(static_cast<std::size_t>(i) * action_dim_, action_dim_));
      after_step(i, envs_[i]->step(a, obs_span(i)));
    }
  }

  void restart(int i) override {
    if (i < 0 || i >= size_) throw EnvError(spec_.id + ": no env " + std::to_string(i) + " of " + std::to_string(size_));
    running_return_[i] = 0.0;
    running_length_[i] = 0;
    envs_[i]->reset(obs_span(i));
  }

  const Env& env(int i) const override { return *envs_.at(i); }

 private:
  static const EnvSpec& first_spec(const std::vector<std::unique_ptr<E>>& envs) {
    if (envs.empty()) throw EnvError("a vector env needs at least one environment");
    return envs.front()->spec();
  }

  std::span<float> obs_span(int i) {
    return {obs_.data() + static_cast<std::size_t>(i) * obs_dim_, static_cast<std::size_t>(obs_dim_)};
  }

  void check_count(std::size_t got, std::size_t want) const {
    if (got != want) {
      throw EnvError(spec_.id + ": " + std::to_string(got) + " action values for " +
                     std::to_string(size_) + " envs, expected " + std::to_string(want));
    }
  }

  // Bookkeeping after env i stepped: episode totals, final observation, auto-reset.
  void after_step(int i, const StepResult& r) {
    rewards_[i] = static_cast<float>(r.reward);
    terminated_[i] = r.terminated;
    truncated_[i] = r.truncated;
    running_return_[i] += r.reward;
    ++running_length_[i];
    if (r.terminated || r.truncated) {
      const std::span<float> o = obs_span(i);
      std::copy(o.begin(), o.end(), final_obs_.begin() + static_cast<std::ptrdiff_t>(i) * obs_dim_);
      episode_return_[i] = running_return_[i];
      episode_length_[i] = running_length_[i];
      running_return_[i] = 0.0;
      running_length_[i] = 0;
      envs_[i]->reset(o);
    }
  }

  std::vector<std::unique_ptr<E>> envs_;
};

}  // namespace ddsrl::envs
