#include "replay/experience_ingest.hpp"

#include <span>

namespace ddsrl::replay {

ExperienceIngest::ExperienceIngest(int n_step, float gamma) : n_(n_step), gamma_(gamma) {
  NStepBuilder check(n_step, gamma);  // validates the arguments
}

void ExperienceIngest::add(const msg::Experience& c, std::vector<Transition>& out) {
  auto [it, fresh] = last_chunk_.try_emplace(c.index(), c.incarnation(), c.chunk_number());
  if (!fresh) {
    const bool continues = it->second.first == c.incarnation() && it->second.second + 1 == c.chunk_number();
    if (!continues) {
      ++breaks_;
      for (auto s = streams_.begin(); s != streams_.end();) {
        s = s->first.first == c.index() ? streams_.erase(s) : std::next(s);
      }
    }
    it->second = {c.incarnation(), c.chunk_number()};
  }
  const std::size_t obs = c.obs_dim(), act = c.action_dim();
  for (std::size_t s = 0; s < c.reward().size(); ++s) {
    const auto key = std::make_pair(c.index(), c.env_index()[s]);
    auto stream = streams_.find(key);
    if (stream == streams_.end()) stream = streams_.emplace(key, NStepBuilder(n_, gamma_)).first;
    stream->second.push(std::span<const float>(c.obs().data() + s * obs, obs),
                        std::span<const float>(c.action().data() + s * act, act), c.reward()[s],
                        std::span<const float>(c.next_obs().data() + s * obs, obs), c.terminated()[s], c.truncated()[s],
                        out);
  }
}

}  // namespace ddsrl::replay
