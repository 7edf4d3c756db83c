#include "replay/experience_ingest.hpp"

#include <span>

namespace ddsrl::replay {

ExperienceIngest::ExperienceIngest(int n_step, float gamma) : n_(n_step), gamma_(gamma) {
  NStepBuilder check(n_step, gamma);  // validates the arguments
}

void ExperienceIngest::save(core::io::Writer& out) const {
  out.i32(n_);
  out.f32(gamma_);
  out.u64(breaks_);
  out.u64(last_chunk_.size());
  for (const auto& [actor, last] : last_chunk_) {
    out.u32(actor);
    out.u32(last.first);
    out.u64(last.second);
  }
  out.u64(streams_.size());
  for (const auto& [key, builder] : streams_) {
    out.u32(key.first);
    out.u32(key.second);
    builder.save_state(out);
  }
}

void ExperienceIngest::load(core::io::Reader& in) {
  const std::int32_t n = in.i32("ingest n-step");
  const float gamma = in.f32("ingest gamma");
  if (n != n_ || !(gamma == gamma_)) {
    in.fail("ingest n-step", "n " + std::to_string(n) + ", gamma " + std::to_string(gamma) + " where this replay has n " +
                                 std::to_string(n_) + ", gamma " + std::to_string(gamma_));
  }
  const std::uint64_t breaks = in.u64("ingest stream breaks");
  decltype(last_chunk_) last_chunk;
  const std::size_t actors = in.count("ingest actors", 16, std::size_t(1) << 32);
  for (std::size_t i = 0; i < actors; ++i) {
    const std::uint32_t actor = in.u32("ingest actor");
    const std::uint32_t incarnation = in.u32("ingest actor incarnation");
    const std::uint64_t number = in.u64("ingest actor chunk number");
    if (!last_chunk.try_emplace(actor, incarnation, number).second) in.fail("ingest actor", "actor " + std::to_string(actor) + " twice");
  }
  decltype(streams_) streams;
  const std::size_t count = in.count("ingest streams", 16, std::size_t(1) << 40);
  for (std::size_t i = 0; i < count; ++i) {
    const std::uint32_t actor = in.u32("ingest stream actor");
    const std::uint32_t env = in.u32("ingest stream env");
    NStepBuilder builder(n_, gamma_);
    builder.load_state(in);
    if (last_chunk.count(actor) == 0) in.fail("ingest stream actor", "a stream of actor " + std::to_string(actor) + ", which sent no chunk");
    if (!streams.emplace(std::make_pair(actor, env), std::move(builder)).second) {
      in.fail("ingest stream", "stream (" + std::to_string(actor) + ", " + std::to_string(env) + ") twice");
    }
  }
  breaks_ = breaks;
  last_chunk_ = std::move(last_chunk);
  streams_ = std::move(streams);
}

void ExperienceIngest::add(const core::ChunkView& c, std::vector<Transition>& out, std::vector<Transition>* spare) {
  const core::ChunkHeader& h = c.header;
  auto [it, fresh] = last_chunk_.try_emplace(h.actor, h.incarnation, h.chunk_number);
  if (!fresh) {
    const bool continues = it->second.first == h.incarnation && it->second.second + 1 == h.chunk_number;
    if (!continues) {
      ++breaks_;
      for (auto s = streams_.begin(); s != streams_.end();) {
        s = s->first.first == h.actor ? streams_.erase(s) : std::next(s);
      }
    }
    it->second = {h.incarnation, h.chunk_number};
  }
  const std::size_t obs = c.obs_dim, act = c.action_dim;
  // Consecutive steps of one env (a chunk of a single-env actor is all one stream) look their
  // stream up once: a map's elements stay where they are while others are added.
  NStepBuilder* stream = nullptr;
  std::uint32_t stream_env = 0;
  for (std::size_t s = 0; s < c.reward.size(); ++s) {
    if (stream == nullptr || c.env_index[s] != stream_env) {
      stream_env = c.env_index[s];
      const auto key = std::make_pair(h.actor, stream_env);
      auto it = streams_.find(key);
      if (it == streams_.end()) it = streams_.emplace(key, NStepBuilder(n_, gamma_)).first;
      stream = &it->second;
    }
    stream->push(c.obs.subspan(s * obs, obs), c.action.subspan(s * act, act), c.reward[s],
                 c.next_obs.subspan(s * obs, obs), c.terminated[s] != 0, c.truncated[s] != 0, out, spare);
  }
}

}  // namespace ddsrl::replay
