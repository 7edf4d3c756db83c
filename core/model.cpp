#include "core/model.hpp"

#include <sstream>
#include <stdexcept>

#include "core/policy.hpp"
#include "core/q_network.hpp"
#include "core/squashed_policy.hpp"

namespace ddsrl::core {
namespace {

std::string joined(const std::vector<int>& sizes) {
  std::string s;
  for (std::size_t i = 0; i < sizes.size(); ++i) s += (i ? "-" : "") + std::to_string(sizes[i]);
  return s;
}

}  // namespace

std::uint64_t ModelLayout::hash() const {
  std::ostringstream s;
  s << kind << ';' << obs_dim << ';' << action_dim << ';' << discrete << ';' << joined(policy_sizes) << ';'
    << joined(value_sizes) << ';' << activation << ';' << dueling;
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : s.str()) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  return h;
}

std::string ModelLayout::describe() const {
  std::string s = kind + " " + joined(policy_sizes);
  if (!value_sizes.empty()) s += " / " + joined(value_sizes);
  s += " " + activation;
  if (dueling) s += " dueling";
  return s;
}

std::unique_ptr<Model> load_model(const std::string& kind, io::Reader& in) {
  // One line per model kind: what a new kind of network adds here.
  if (kind == ActorCritic::kKind) return std::make_unique<ActorCritic>(ActorCritic::load(in));
  if (kind == ActorCritic::kSdeKind) return std::make_unique<ActorCritic>(ActorCritic::load(in, true));
  if (kind == QNetwork::kKind) return std::make_unique<QNetwork>(QNetwork::load(in));
  if (kind == SquashedPolicy::kKind) return std::make_unique<SquashedPolicy>(SquashedPolicy::load(in));
  in.fail("model kind", "unknown model kind '" + kind + "' (known: actor_critic, actor_critic_sde, q, squashed)");
}

void write_model(io::Writer& out, const Model& model) {
  out.string(model.layout().kind);
  model.save(out);
}

std::unique_ptr<Model> read_model(io::Reader& in) {
  const std::string kind = in.string("model kind", 64);
  return load_model(kind, in);
}

}  // namespace ddsrl::core
