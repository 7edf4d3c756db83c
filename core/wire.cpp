#include "core/wire.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace ddsrl::core::wire {
namespace {

std::vector<std::uint32_t> sizes_of(const nn::Mlp<float>& net) {
  return std::vector<std::uint32_t>(net.spec().sizes.begin(), net.spec().sizes.end());
}

std::string joined(const std::vector<std::uint32_t>& sizes) {
  std::string s;
  for (std::size_t i = 0; i < sizes.size(); ++i) s += (i ? "-" : "") + std::to_string(sizes[i]);
  return s;
}

std::string canonical(const msg::ModelLayout& l) {
  std::ostringstream s;
  s << l.model() << ';' << l.obs_dim() << ';' << l.action_dim() << ';' << l.discrete() << ';' << joined(l.policy_sizes())
    << ';' << joined(l.value_sizes()) << ';' << l.activation() << ';' << l.dueling();
  return s.str();
}

template <class Vec>
void append(std::vector<float>& out, const Vec& v) {
  out.insert(out.end(), v.data(), v.data() + v.size());
}

std::string check_layout(const msg::Parameters& in, const msg::ModelLayout& mine, std::size_t weights) {
  const msg::ModelLayout& theirs = in.layout();
  if (theirs.hash() != layout_hash(theirs)) return "layout hash " + std::to_string(theirs.hash()) + " is corrupt";
  if (theirs.hash() != mine.hash()) return "layout " + describe(theirs) + " does not match this model's " + describe(mine);
  if (in.weights().size() != weights) {
    return std::to_string(in.weights().size()) + " weights where the layout needs " + std::to_string(weights);
  }
  for (float w : in.weights()) {
    if (!std::isfinite(w)) return "non-finite weights";
  }
  return "";
}

}  // namespace

std::uint64_t layout_hash(const msg::ModelLayout& layout) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : canonical(layout)) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  return h;
}

std::string describe(const msg::ModelLayout& l) {
  std::string s = l.model() + " " + joined(l.policy_sizes());
  if (!l.value_sizes().empty()) s += " / " + joined(l.value_sizes());
  s += " " + l.activation();
  if (l.dueling()) s += " dueling";
  return s;
}

msg::ModelLayout layout_of(const ActorCritic& policy) {
  msg::ModelLayout l;
  l.model("actor_critic");
  l.obs_dim(static_cast<std::uint32_t>(policy.spec().obs_dim));
  l.action_dim(static_cast<std::uint32_t>(policy.spec().action_dim));
  l.discrete(policy.spec().discrete);
  l.policy_sizes(sizes_of(policy.policy()));
  l.value_sizes(sizes_of(const_cast<ActorCritic&>(policy).value_net()));
  l.activation(nn::to_string(policy.spec().activation));
  l.dueling(false);
  l.hash(layout_hash(l));
  return l;
}

msg::ModelLayout layout_of(const nn::Mlp<float>& q, bool dueling) {
  msg::ModelLayout l;
  l.model("q");
  l.obs_dim(static_cast<std::uint32_t>(q.input_size()));
  l.action_dim(static_cast<std::uint32_t>(q.output_size() - (dueling ? 1 : 0)));
  l.discrete(true);
  l.policy_sizes(sizes_of(q));
  l.activation(nn::to_string(q.spec().hidden));
  l.dueling(dueling);
  l.hash(layout_hash(l));
  return l;
}

void pack(const ActorCritic& policy, msg::Parameters& out) {
  out.layout(layout_of(policy));
  std::vector<float>& w = out.weights();
  w.clear();
  append(w, policy.policy().params());
  append(w, const_cast<ActorCritic&>(policy).value_net().params());
  append(w, policy.log_std());
  const ObsNormalizer& n = policy.normalizer();
  out.obs_mean(std::vector<double>(n.mean().data(), n.mean().data() + n.mean().size()));
  out.obs_var(std::vector<double>(n.var().data(), n.var().data() + n.var().size()));
  out.obs_count(n.count());
}

void pack(const nn::Mlp<float>& q, bool dueling, msg::Parameters& out) {
  out.layout(layout_of(q, dueling));
  out.weights().assign(q.params().data(), q.params().data() + q.params().size());
  out.obs_mean({});
  out.obs_var({});
  out.obs_count(0);
}

std::string unpack(const msg::Parameters& in, ActorCritic& policy) {
  const auto np = policy.policy().num_params(), nv = policy.value_net().num_params(), ns = policy.log_std().size();
  std::string why = check_layout(in, layout_of(policy), static_cast<std::size_t>(np + nv + ns));
  if (!why.empty()) return why;
  ObsNormalizer& n = policy.normalizer();
  if (in.obs_mean().size() != static_cast<std::size_t>(n.dim()) || in.obs_var().size() != in.obs_mean().size()) {
    return "observation statistics of dimension " + std::to_string(in.obs_mean().size()) + " where the policy has " +
           std::to_string(n.dim());
  }
  if (n.enabled()) {
    try {
      n.set_statistics(Eigen::Map<const Eigen::VectorXd>(in.obs_mean().data(), n.dim()),
                       Eigen::Map<const Eigen::VectorXd>(in.obs_var().data(), n.dim()), in.obs_count());
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
  }
  const float* w = in.weights().data();
  policy.policy().params() = Eigen::Map<const Eigen::VectorXf>(w, np);
  policy.value_net().params() = Eigen::Map<const Eigen::VectorXf>(w + np, nv);
  policy.log_std() = Eigen::Map<const Eigen::VectorXf>(w + np + nv, ns);
  return "";
}

std::string unpack(const msg::Parameters& in, nn::Mlp<float>& q, bool dueling) {
  std::string why = check_layout(in, layout_of(q, dueling), static_cast<std::size_t>(q.num_params()));
  if (!why.empty()) return why;
  q.params() = Eigen::Map<const Eigen::VectorXf>(in.weights().data(), q.num_params());
  return "";
}

void to_message(const Rollout& r, bool discrete, msg::Experience& out) {
  const int n = r.size();
  out.obs_dim(static_cast<std::uint32_t>(r.obs.rows()));
  out.action_dim(discrete ? 1U : static_cast<std::uint32_t>(r.continuous_actions.rows()));
  out.steps(static_cast<std::uint32_t>(r.steps));
  out.envs(static_cast<std::uint32_t>(r.envs));
  out.env_index().resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) out.env_index()[static_cast<std::size_t>(i)] = static_cast<std::uint32_t>(i % r.envs);
  out.obs().assign(r.obs.data(), r.obs.data() + r.obs.size());
  if (discrete) {
    out.action().assign(r.discrete_actions.begin(), r.discrete_actions.end());
  } else {
    out.action().assign(r.continuous_actions.data(), r.continuous_actions.data() + r.continuous_actions.size());
  }
  out.reward().assign(r.reward.data(), r.reward.data() + n);
  out.next_obs().clear();  // GAE needs only V(final obs), carried in bootstrap_value
  out.terminated().assign(r.terminated.begin(), r.terminated.end());
  out.truncated().assign(r.truncated.begin(), r.truncated.end());
  out.log_prob().assign(r.log_prob.data(), r.log_prob.data() + n);
  out.value().assign(r.value.data(), r.value.data() + n);
  out.bootstrap_value().assign(r.final_value.data(), r.final_value.data() + n);
  out.last_value().assign(r.last_value.data(), r.last_value.data() + r.envs);
}

void from_messages(const std::vector<const msg::Experience*>& chunks, bool discrete, Rollout& out) {
  if (chunks.empty()) throw std::invalid_argument("no chunks");
  const int T = static_cast<int>(chunks[0]->steps());
  const int obs_dim = static_cast<int>(chunks[0]->obs_dim());
  const int act_dim = static_cast<int>(chunks[0]->action_dim());
  int K = 0;
  for (const msg::Experience* c : chunks) {
    if (static_cast<int>(c->steps()) != T || static_cast<int>(c->obs_dim()) != obs_dim ||
        static_cast<int>(c->action_dim()) != act_dim) {
      throw std::invalid_argument("on-policy chunks of different lengths or sizes");
    }
    K += static_cast<int>(c->envs());
  }
  const int n = T * K;
  out.steps = T;
  out.envs = K;
  out.obs.resize(obs_dim, n);
  if (discrete) {
    out.discrete_actions.resize(static_cast<std::size_t>(n));
    out.continuous_actions.resize(0, 0);
  } else {
    out.discrete_actions.clear();
    out.continuous_actions.resize(act_dim, n);
  }
  out.log_prob.resize(n);
  out.value.resize(n);
  out.reward.resize(n);
  out.final_value.resize(n);
  out.terminated.resize(static_cast<std::size_t>(n));
  out.truncated.resize(static_cast<std::size_t>(n));
  out.last_value.resize(K);
  int offset = 0;
  for (const msg::Experience* c : chunks) {
    const int k = static_cast<int>(c->envs());
    for (int t = 0; t < T; ++t) {
      for (int i = 0; i < k; ++i) {
        const int src = t * k + i, dst = t * K + offset + i;
        const auto s = static_cast<std::size_t>(src), d = static_cast<std::size_t>(dst);
        out.obs.col(dst) = Eigen::Map<const Eigen::VectorXf>(c->obs().data() + s * obs_dim, obs_dim);
        if (discrete) {
          out.discrete_actions[d] = static_cast<int>(c->action()[s]);
        } else {
          out.continuous_actions.col(dst) = Eigen::Map<const Eigen::VectorXf>(c->action().data() + s * act_dim, act_dim);
        }
        out.log_prob(dst) = c->log_prob()[s];
        out.value(dst) = c->value()[s];
        out.reward(dst) = c->reward()[s];
        out.final_value(dst) = c->bootstrap_value()[s];
        out.terminated[d] = c->terminated()[s];
        out.truncated[d] = c->truncated()[s];
      }
    }
    for (int i = 0; i < k; ++i) out.last_value(offset + i) = c->last_value()[static_cast<std::size_t>(i)];
    offset += k;
  }
}

}  // namespace ddsrl::core::wire
