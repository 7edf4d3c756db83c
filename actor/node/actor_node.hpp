// `ddsrl actor`: K environments stepped by a behaviour (actor/behaviour.hpp) with batched
// inference, experience published in chunks tagged with the policy version (DESIGN.md, "The
// shape"): the DDS adapter around a Behaviour. New Parameters are swapped into the model
// between chunks; parameters whose layout does not match the model built from the run's
// config are refused and logged, and the actor keeps its current weights.
//
// Rollouts: after each chunk the actor waits for the next version, or runs ahead by at most
// max_policy_lag chunks on the weights it has. Transitions: it waits only for the first
// weights.
//
// Pacing, whatever the transport: the actor keeps at most pacing_window chunks beyond the
// newest the replay says it took in (ReplayProgress), so the replay's rate limiter (which stops
// it taking chunks) paces the actors even on a lossy profile that gives no back-pressure. When
// nothing has been taken for pacing_timeout seconds (the chunks in flight were lost), the actor
// sends one more; an on-policy actor whose last chunk was lost collects another on the same
// version instead of waiting for a version that cannot come, and so does one whose last chunk
// was taken in but no version came for recollect_after (the learner that took it may have
// died with it: a member of a learner group, whose restart joins with the group's state, and
// the others wait for its part of the update).
//
// Resend after a replay restart: the actor keeps its chunks beyond the newest one the older of
// the replay's two kept snapshots holds (ReplayProgress.durable, what every future restart of
// the replay can restore; beyond the newest taken in when the replay writes no snapshots), at
// most resend_chunks of them. A new replay incarnation's durable positions replace the earlier
// one's, and until it publishes any, nothing more is dropped. When a ReplayProgress comes from a
// replay incarnation it has not seen before (a restarted replay), it sends again, in order and
// before anything new, every kept chunk beyond what that replay says it holds, each flagged
// (Experience.resend: 2 when an earlier replay had taken it in, else 1); the replay drops what
// it has (replay/chunk_sequencer.hpp). Until the restarted replay has taken in every chunk
// sent before it came, a pause of pacing_timeout with nothing taken sends again from the newest
// it took. Chunks the buffer had to drop before they were durable are counted
// (resend.overflow): what a replay restart then would lose.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "actor/behaviour.hpp"
#include "core/acting_spec.hpp"
#include "core/dds/node.hpp"
#include "core/dds/participant.hpp"
#include "core/dds/wire.hpp"
#include "core/experience.hpp"
#include "core/model.hpp"

namespace ddsrl::actor {

struct ActorNodeOptions {
  core::dds::ParticipantOptions dds;
  core::dds::NodeId id;  // role "actor"
  std::string env_id;
  std::vector<std::string> env_options;
  int envs = 1;
  std::uint64_t seed = 1;
  std::shared_ptr<core::Model> model;  // the run's model; its weights come from the learner
  core::ExperienceKind experience = core::ExperienceKind::kRollouts;
  core::ActingSpec acting;
  ActorPlace place;
  ExpertFactory expert;    // the "imitation" behaviour's labeller (actor/behaviour.hpp)
  int max_policy_lag = 0;  // rollouts: chunks beyond the first on one version
  int pacing_window = 8;   // chunks beyond the replay's newest; 0: no pacing
  double pacing_timeout = 1.0;
  // Rollouts: seconds after our last chunk was taken in with no new version before another is
  // collected on the same one (0: never). For a learner group (fleet.learners > 1), whose member
  // may die with rollouts it had taken while the others wait for its part of the update; one
  // learner publishes a new version itself when no update came for 10 s (learner/node).
  double recollect_after = 0;
  std::size_t resend_chunks = 4096;  // the resend buffer's bound, in chunks
  // Replay shards (core/replay_shards.hpp): with more than one, the actor's experience goes to
  // shard core::shard_of(index, replay_shards) alone, and only that shard's ReplayProgress
  // paces it and tells it of restarts.
  int replay_shards = 1;
};

class ActorNode final : public core::dds::NodeWork {
 public:
  // Creates the environments, the behaviour and the participant. Throws envs::EnvError,
  // DdsError or std::invalid_argument.
  explicit ActorNode(ActorNodeOptions options);
  ~ActorNode() override;

  // Runs until core::stop_requested() or a "stop" Control. Returns 0.
  int run();

  // core::dds::NodeWork.
  bool step() override;
  // Ready once it can do its job: it has weights and the replay's reader listens.
  std::string state() const override { return have_weights_ && experience_->matched() > 0 ? "ready" : "starting"; }
  void fill_status(msg::Status& status) override;
  void finish() override;

 private:
  void take_parameters();
  void take_progress();
  bool may_collect();
  // A restarted replay holds our chunks up to `from` (-1: none): send again from there.
  // `new_replay`: the first resend to this replay incarnation (logged), not a retry.
  void resend_from(std::int64_t from, bool new_replay);
  // Drops kept chunks the replay no longer needs (and, beyond resend_chunks, the oldest).
  void trim();

  ActorNodeOptions o_;
  std::uint32_t shard_ = 0;  // the replay shard its experience goes to
  std::unique_ptr<envs::VectorEnv> venv_;
  std::unique_ptr<Behaviour> behaviour_;
  core::dds::Signal signal_;
  std::unique_ptr<core::dds::Participant> participant_;
  std::unique_ptr<core::dds::NodeLoop> loop_;
  double next_match_report_ = 0.0;  // loop seconds of the next "no replay yet" warning
  std::unique_ptr<core::dds::Writer<msg::Experience>> experience_;
  std::unique_ptr<core::dds::Reader<msg::Parameters>> parameters_;
  std::unique_ptr<core::dds::Reader<msg::ReplayProgress>> progress_;
  core::ExperienceChunk chunk_;
  // Chunks kept_first_ .. chunk_number_ - 1, as sent; next_send_ is the next one to write.
  std::deque<msg::Experience> kept_;
  msg::Experience spare_;  // a dropped chunk's buffers, reused for the next one
  std::uint64_t kept_first_ = 0, next_send_ = 0;
  // The replay: its incarnations seen, the current one, whether it snapshots, and the newest of
  // our chunks its newest snapshot holds.
  std::set<std::uint32_t> replays_seen_;
  std::uint32_t replay_ = 0;
  bool replay_snapshots_ = false;
  std::int64_t durable_ = -1;
  std::int64_t resync_until_ = -1;  // after a resend: the newest chunk sent before it; -1 none
  std::chrono::steady_clock::time_point taken_moved_{};
  std::uint64_t replay_restarts_ = 0, chunks_sent_again_ = 0, overflow_ = 0;
  bool have_weights_ = false;
  core::dds::wire::ParametersOrder order_;  // of the weights in use
  std::uint64_t version_ = 0, chunk_number_ = 0, chunks_at_version_ = 0, refused_ = 0, reported_episodes_ = 0;
  std::int64_t taken_ = -1;  // the newest of our chunks the replay took in
  std::chrono::steady_clock::time_point waiting_since_{};  // for the replay, or for a version
  bool waiting_ = false;
  std::uint64_t probes_ = 0, resent_ = 0, recollected_ = 0, paced_ = 0, refused_identities_ = 0;
};

}  // namespace ddsrl::actor
