#include "core/policy.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>

#include "core/nn/distributions.hpp"

namespace ddsrl::core {
namespace {

nn::MlpSpec mlp_spec(const PolicySpec& s, int out) {
  nn::MlpSpec m;
  m.sizes.push_back(s.obs_dim);
  for (int h : s.hidden) m.sizes.push_back(h);
  m.sizes.push_back(out);
  m.hidden = s.activation;
  return m;
}

std::vector<double> gains(std::size_t hidden_layers, double last) {
  std::vector<double> g(hidden_layers, std::sqrt(2.0));
  g.push_back(last);
  return g;
}

const PolicySpec& checked(const PolicySpec& s) {
  if (s.obs_dim < 1 || s.action_dim < 1) throw std::invalid_argument("policy needs obs and action sizes");
  if (s.sde && s.discrete) throw std::invalid_argument("policy.sde (gSDE) needs a box action space");
  if (s.sde && s.hidden.empty()) throw std::invalid_argument("policy.sde (gSDE) needs a hidden layer: its features");
  return s;
}

Eigen::Index log_std_size(const PolicySpec& s) {
  if (s.discrete) return 0;
  return s.sde ? static_cast<Eigen::Index>(s.hidden.back()) * s.action_dim : s.action_dim;
}

}  // namespace

ActorCritic::ActorCritic(PolicySpec spec, std::uint64_t seed)
    : spec_(std::move(checked(spec))),
      pi_(mlp_spec(spec_, spec_.action_dim)),
      vf_(mlp_spec(spec_, 1)),
      log_std_(Vector::Constant(log_std_size(spec_), spec_.init_log_std)),
      normalizer_(spec_.normalize_obs ? ObsNormalizer(spec_.obs_dim) : ObsNormalizer()) {
  std::mt19937_64 rng(seed);
  pi_.init_orthogonal(rng, gains(spec_.hidden.size(), 0.01));
  vf_.init_orthogonal(rng, gains(spec_.hidden.size(), 1.0));
}

void ActorCritic::act(const Eigen::Ref<const Matrix>& obs, std::mt19937_64& rng, bool deterministic,
                      std::vector<int>& discrete, Matrix& continuous, Vector& log_prob, Vector& value_out) {
  const Matrix& out = pi_.forward(obs, pi_cache_);
  const auto batch = obs.cols();
  if (spec_.discrete) {
    nn::log_softmax<float>(out, logp_);
    discrete.resize(static_cast<std::size_t>(batch));
    if (deterministic) {
      for (Eigen::Index b = 0; b < batch; ++b) logp_.col(b).maxCoeff(&discrete[b]);
    } else {
      nn::categorical_sample<float>(logp_, rng, discrete);
    }
    log_prob = nn::categorical_log_prob<float>(logp_, discrete);
  } else if (spec_.sde) {
    const Matrix& phi = sde_phi(pi_cache_);
    if (deterministic) {
      continuous = out;
    } else {
      if (noise_.cols() != batch || noise_.rows() != log_std_.size()) reset_noise(batch, rng);
      nn::sde_act<float>(out, phi, noise_, continuous);
    }
    nn::sde_std<float>(phi, sde_log_std(), std_);
    log_prob = nn::gaussian_log_prob_std<float>(out, std_, continuous);
  } else {
    if (deterministic) {
      continuous = out;
    } else {
      nn::gaussian_sample<float>(out, log_std_, rng, continuous);
    }
    log_prob = nn::gaussian_log_prob<float>(out, log_std_, continuous);
  }
  value(obs, value_out);
}

void ActorCritic::reset_noise(Eigen::Index batch, std::mt19937_64& rng) {
  if (!spec_.sde) return;
  // Drawn from a stream of its own, seeded through splitmix64 from one draw of `rng`: a run
  // seeds its collector as it seeded this network's initialization (one run seed), and noise
  // drawn from the same sequence as the first layer's Gaussian weights lines up with them. With
  // one hidden layer phi is nearly W obs, so E^T phi came out about ||E|| |obs| (z of 15 to 20,
  // and PPO's ratios overflowed) instead of N(0, sigma^2).
  std::uint64_t z = rng() + 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  std::mt19937_64 stream(z ^ (z >> 31));
  nn::sde_sample_noise<float>(sde_log_std(), batch, stream, noise_);
}

ActorCritic::ActorCritic(PolicySpec spec, nn::Mlp<float> pi, nn::Mlp<float> vf, Vector log_std, ObsNormalizer normalizer)
    : spec_(std::move(spec)),
      pi_(std::move(pi)),
      vf_(std::move(vf)),
      log_std_(std::move(log_std)),
      normalizer_(std::move(normalizer)) {}

void ActorCritic::save(io::Writer& out) const {
  out.boolean(spec_.discrete);
  pi_.save(out);
  vf_.save(out);
  out.floats({log_std_.data(), static_cast<std::size_t>(log_std_.size())});
  normalizer_.save(out);
}

ActorCritic ActorCritic::load(io::Reader& in, bool sde) {
  PolicySpec spec;
  spec.sde = sde;
  spec.discrete = in.boolean("actor-critic discrete");
  nn::Mlp<float> pi = nn::Mlp<float>::load(in);
  nn::Mlp<float> vf = nn::Mlp<float>::load(in);
  spec.obs_dim = pi.input_size();
  spec.action_dim = pi.output_size();
  spec.hidden.assign(pi.spec().sizes.begin() + 1, pi.spec().sizes.end() - 1);
  spec.activation = pi.spec().hidden;
  // At most what the networks call for (a gSDE matrix may hold more than kMaxWidth), and never
  // more than the bytes left hold (the reader checks).
  const std::size_t most = spec.sde && !spec.hidden.empty()
                               ? std::max<std::size_t>(nn::Mlp<float>::kMaxWidth,
                                                       static_cast<std::size_t>(spec.hidden.back()) * spec.action_dim)
                               : nn::Mlp<float>::kMaxWidth;
  const std::vector<float> log_std = in.floats("actor-critic log_std", most);
  ObsNormalizer normalizer = ObsNormalizer::load(in);
  spec.normalize_obs = normalizer.enabled();
  std::vector<int> value_sizes = pi.spec().sizes;
  value_sizes.back() = 1;
  if (vf.spec().sizes != value_sizes || vf.spec().hidden != pi.spec().hidden ||
      pi.spec().output != nn::Activation::kIdentity || vf.spec().output != nn::Activation::kIdentity) {
    in.fail("actor-critic", "the value network does not fit the policy network (sizes or activations)");
  }
  if (sde && (spec.discrete || spec.hidden.empty())) {
    in.fail("actor-critic", std::string("a gSDE policy ") + (spec.discrete ? "of discrete actions" : "without a hidden layer"));
  }
  if (log_std.size() != static_cast<std::size_t>(log_std_size(spec))) {
    in.fail("actor-critic log_std",
            std::to_string(log_std.size()) + " values for a " +
                (spec.discrete ? "discrete policy (none)"
                 : sde ? "gSDE policy of " + std::to_string(spec.hidden.back()) + " features x " +
                             std::to_string(spec.action_dim) + " actions"
                       : "box of " + std::to_string(spec.action_dim)));
  }
  for (float v : log_std) {
    if (!std::isfinite(v)) in.fail("actor-critic log_std", "NaN or infinite");
  }
  if (normalizer.enabled() && normalizer.dim() != spec.obs_dim) {
    in.fail("observation statistics", std::to_string(normalizer.dim()) + " dimensions for a network of " +
                                          std::to_string(spec.obs_dim) + " inputs");
  }
  Vector ls = log_std.empty() ? Vector() : Eigen::Map<const Vector>(log_std.data(), static_cast<Eigen::Index>(log_std.size()));
  return ActorCritic(std::move(spec), std::move(pi), std::move(vf), std::move(ls), std::move(normalizer));
}

void ActorCritic::value(const Eigen::Ref<const Matrix>& obs, Vector& out) {
  out = vf_.forward(obs, vf_cache_).row(0).transpose();
}

}  // namespace ddsrl::core

namespace ddsrl::core {
namespace {
std::vector<int> sizes_of(const nn::Mlp<float>& net) { return net.spec().sizes; }
}  // namespace

ModelLayout ActorCritic::layout() const {
  ModelLayout l;
  l.kind = spec_.sde ? kSdeKind : kKind;
  l.obs_dim = spec_.obs_dim;
  l.action_dim = spec_.action_dim;
  l.discrete = spec_.discrete;
  l.policy_sizes = sizes_of(pi_);
  l.value_sizes = sizes_of(vf_);
  l.activation = nn::to_string(spec_.activation);
  return l;
}

std::size_t ActorCritic::num_weights() const {
  return static_cast<std::size_t>(pi_.num_params() + vf_.num_params() + log_std_.size());
}

void ActorCritic::get_weights(std::vector<float>& out) const {
  out.clear();
  out.reserve(num_weights());
  out.insert(out.end(), pi_.params().data(), pi_.params().data() + pi_.num_params());
  out.insert(out.end(), vf_.params().data(), vf_.params().data() + vf_.num_params());
  out.insert(out.end(), log_std_.data(), log_std_.data() + log_std_.size());
}

void ActorCritic::set_weights(std::span<const float> w) {
  if (w.size() != num_weights()) {
    throw std::invalid_argument(std::to_string(w.size()) + " weights where the actor-critic has " +
                                std::to_string(num_weights()));
  }
  const auto np = pi_.num_params(), nv = vf_.num_params();
  pi_.params() = Eigen::Map<const Vector>(w.data(), np);
  vf_.params() = Eigen::Map<const Vector>(w.data() + np, nv);
  log_std_ = Eigen::Map<const Vector>(w.data() + np + nv, log_std_.size());
}

void ActorCritic::act_deterministic(const Eigen::Ref<const Eigen::MatrixXf>& raw_obs, std::vector<int>& discrete,
                                    Eigen::MatrixXf& continuous) {
  Matrix normalized;
  Vector log_prob, value_out;
  normalizer_.normalize(raw_obs, normalized);
  std::mt19937_64 unused(0);  // the mode needs no randomness
  act(normalized, unused, true, discrete, continuous, log_prob, value_out);
}

}  // namespace ddsrl::core
