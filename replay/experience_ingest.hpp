// Off-policy experience chunks -> n-step transitions, per (actor, env) stream: the replay
// service's insert path (and what `ddsrl bench transport` measures as "replay"). A restarted
// actor (new incarnation) or a gap in its chunk numbers (a lossy QoS profile) breaks its
// streams, so an n-step return never spans steps that were not consecutive. Chunks must be
// validated first (replay/chunk_validator). Not thread-safe.
#pragma once

#include <cstdint>
#include <map>
#include <utility>
#include <vector>

#include "core/experience.hpp"
#include "replay/nstep.hpp"

namespace ddsrl::replay {

class ExperienceIngest {
 public:
  // Throws std::invalid_argument for n < 1 or gamma outside [0, 1].
  ExperienceIngest(int n_step, float gamma);

  // Appends the transitions the chunk completes to `out`; with `spare`, their arrays are
  // reused from its transitions where it has some (NStepBuilder::push).
  void add(const core::ChunkView& chunk, std::vector<Transition>& out, std::vector<Transition>* spare = nullptr);

  // Times a stream was broken by a restart or a gap.
  std::uint64_t stream_breaks() const { return breaks_; }

  // The n-step streams exactly, so that a restored ingest completes the same transitions from
  // the following chunks: i32 n, f32 gamma, u64 breaks, u64 count and per actor u32 actor,
  // u32 incarnation, u64 chunk number (its last chunk), u64 count and per stream u32 actor,
  // u32 env, its NStepBuilder state. load() into an ingest made with the same n and gamma
  // throws core::io::FormatError for another n or gamma, duplicates or malformed data, and
  // leaves the ingest unchanged then.
  void save(core::io::Writer& out) const;
  void load(core::io::Reader& in);

 private:
  int n_;
  float gamma_;
  std::map<std::pair<std::uint32_t, std::uint32_t>, NStepBuilder> streams_;  // (actor, env)
  std::map<std::uint32_t, std::pair<std::uint32_t, std::uint64_t>> last_chunk_;  // actor -> (incarnation, number)
  std::uint64_t breaks_ = 0;
};

}  // namespace ddsrl::replay
