// `ddsrl learner`: one algorithm of learner/ fed over DDS (DESIGN.md, "The shape"), the DDS
// adapter around a RolloutLearner or a TransitionLearner. It keeps `inflight` sample requests
// outstanding at the replay service, so a reply is already on its way while it trains on the
// previous one and it never idles on a round trip; it publishes Parameters every
// `publish_every` updates with a version rising by one.
//
// Rollouts (ppo, a2c, trpo): requests whole rollout chunks from the replay's queue, drops and
// counts chunks whose policy version is more than `max_policy_lag` behind its own, and
// updates on `chunks_per_update` chunks side by side (one version per update). It keeps the
// run's observation statistics and reward scale: every chunk's moments are merged into them
// (exactly: the merged moments of disjoint sets are those of their union) and they go out with
// the Parameters, so every actor normalizes with the statistics of the version it acts with.
// Transitions (dqn): requests batches of replay.batch_size and returns new priorities for
// prioritized tables.
//
// Replay shards (core/replay_shards.hpp): with `replay_shards` > 1 every batch is asked of all
// shards at once, each for its part in proportion to the transitions it last reported
// holding; the batch is trained on when every part has come (merge_shard_batches: importance
// weights of the draw as it happened), and each shard gets back the priorities of its own keys.
// Rollout chunks are asked of each shard's queue, `inflight` requests per shard.
//
// Data-parallel learners (`learners` > 1, learner/node/learner_group.hpp): this learner is
// one of a group that trains one model. It asks for its own part of every batch (the replay
// answers it on its own reply topic, ddsrl/sample_reply/learner-<index>), combines every
// update's gradients with the others', and publishes Parameters only while it coordinates
// the group (the lowest index alive); every member counts versions alike, so a takeover
// publishes versions that keep rising. It trains only once it is a member: a learner that
// starts takes the group's whole state first, and one expelled from the group (its weights
// differ, it was dropped) throws LearnerGroup::Expelled out of run(), so that its restart
// joins again.
//
// Snapshots (learner/learner_snapshot.hpp: weights, learner state, counters, statistics) go to
// `snapshot_dir` through core::io::SnapshotStore (the newest two kept): once at a fresh start,
// every `snapshot_seconds`, on a Control checkpoint and on SIGTERM before it exits. At start it
// restores the newest snapshot that verifies (a corrupt newer one is logged with its file,
// section and reason, and passed over) and runs as the next epoch, publishing versions past
// the snapshot's and past `min_version`: actors and the launcher order Parameters by (epoch,
// version), so they take the restarted learner's weights and never an older life's. A
// snapshot blocks the loop while it is written (about 10 ms for CartPole DQN's 1.1 MB,
// `ddsrl bench snapshot`): it holds the state between two updates, never a torn one.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/chunk_validator.hpp"
#include "core/dds/node.hpp"
#include "core/dds/participant.hpp"
#include "core/io/snapshot_store.hpp"
#include "learner/algorithm.hpp"
#include "learner/learner_snapshot.hpp"
#include "learner/node/learner_group.hpp"

namespace ddsrl::learner {

struct LearnerNodeOptions {
  core::dds::ParticipantOptions dds;
  core::dds::NodeId id;  // role "learner"
  std::shared_ptr<const Algorithm> algorithm;
  Problem problem;
  std::uint64_t seed = 1;
  int publish_every = 1;  // updates between Parameters
  int inflight = 4;       // batches (rollouts: requests per shard) kept outstanding
  int replay_shards = 1;  // fleet.replay_shards
  int learners = 1;       // fleet.learners: the group this one is learner id.index of
  std::chrono::milliseconds group_peer_timeout{5000};     // LearnerGroup::Options::peer_timeout
  std::chrono::milliseconds group_absent_timeout{60000};  // LearnerGroup::Options::absent_timeout
  // The most a shard's table holds (transitions): a reply or progress claiming more is refused.
  std::int64_t shard_capacity = std::int64_t{1} << 40;
  // Rollouts.
  int chunks_per_update = 1;
  int max_policy_lag = 0;
  // Transitions.
  std::string table = "replay";
  // Checkpoints a Control asks for go to <run_folder>/checkpoints/<path>, nowhere else.
  std::string run_folder = ".";
  // The metadata of its checkpoints, which are policy files (core/policy_file.hpp).
  nlohmann::json checkpoint_metadata = nlohmann::json::object();
  // Snapshots: the folder ("": none), their period (0: only at a fresh start, on a Control
  // checkpoint and on SIGTERM), and the lowest version and epoch to publish (a launcher that
  // restarts the learner passes values above every one it has seen).
  std::string snapshot_dir;
  double snapshot_seconds = 5;
  std::uint64_t min_version = 0;
  std::uint32_t min_epoch = 0;
};

class LearnerNode final : public core::dds::NodeWork {
 public:
  // Creates the participant, the model and the learner. Throws DdsError or
  // std::invalid_argument.
  explicit LearnerNode(LearnerNodeOptions options);
  ~LearnerNode() override;

  // Trains until core::stop_requested() or a "stop" Control; publishes the last weights
  // before returning. Returns 0.
  int run();

  // core::dds::NodeWork.
  bool step() override;
  std::string state() const override {
    return requested_ && (!group_ || group_->phase() == LearnerGroup::Phase::kMember) ? "ready" : "starting";
  }
  void fill_status(msg::Status& status) override;
  std::string checkpoint(const std::string& path) override;
  void finish() override;

 private:
  // step() but for a stop that came while waiting in a group's round (LearnerGroup::Interrupted).
  bool step_once();
  // Asks for one batch: of every shard its part (transitions), or one rollout request of
  // `shard`'s queue.
  void request(std::uint32_t shard = 0);
  // Writes one request for `size` items to `shard`; its id, or nothing when it could not be written.
  std::optional<std::uint64_t> send_request(std::uint32_t shard, std::uint32_t size);
  // Asks for what a fresh pipeline holds: `inflight` batches (rollouts: per shard).
  void fill_pipeline();
  // Forgets the outstanding requests and asks for `inflight` batches again.
  void reissue(const char* why);
  // Asks replay shard `shard` again for what is outstanding there (its restart, or no reply
  // yet); the other shards' requests stay as they are.
  void reask_shard(std::uint32_t shard, const char* why);
  // Forgets a batch done or given up: its parts still on their way become late answers.
  void retire_batch(std::uint64_t batch_id);
  // Notices a restarted replay, and requests that went unanswered.
  void watch_replay();
  // Why a sampled batch does not fit the network ("" when it does).
  std::string batch_problem(const core::ModelLayout& layout, const core::TransitionBatch& batch) const;
  void rollout_reply(msg::SampleReply& reply);
  // One shard's part of a batch of transitions (the reply answers a request of ours of that shard).
  void transition_part(const msg::SampleReply& reply);
  void learn_transitions(std::uint64_t batch_id);
  void updated();
  // The next version (`next`), or the current one again, to the actors; in a group only its
  // coordinator writes (every member counts the versions).
  void publish(bool next = true);
  // Joins, or keeps up, the learner group; whether this learner may train now.
  bool group_member();
  // The group's whole state, from its coordinator, in place of this learner's.
  void adopt_group_state(const std::vector<std::uint8_t>& bytes);
  // Takes a restored model and learner in place of this learner's (and to the group, if any).
  void commit(RestoredLearner& restored);
  // Hands the current learner to the group for its combinations; throws when it cannot.
  void attach_group();
  std::uint64_t fingerprint();
  // Before each update of a group member: its fingerprint to the group and the Status.
  void begin_group_update();
  // Takes the newest snapshot that verifies into the model, the learner and the counters;
  // false when there is none to take.
  bool restore();
  // Writes a snapshot now (`why` for the log); "" when written, else why not (logged, counted:
  // a failed snapshot never stops the learner).
  std::string write_snapshot(const char* why);
  void snapshot_when_due();
  // Outstanding requests given up (their late replies still taken), their batches no longer
  // the pipeline's: for reissue() and reconnect_replay().
  void abandon_outstanding();
  // "the request writer(s) match N reader(s), the reply reader M writer(s)", for the log.
  std::string endpoint_matches() const;
  // The endpoints to the replay (shards): request and priorities writers, the reply reader.
  void make_replay_endpoints();
  // Makes them anew and asks again once they match, as at the start: a one-way loss that
  // lasts (Fast DDS 2.9 with DDS Security now and then stops delivering one writer's samples
  // to one reader while the other direction works: README "Data-parallel learners") is left
  // behind with the old endpoints, the new ones match and exchange keys afresh. Requests still
  // open stay acceptable as late answers.
  void reconnect_replay(const std::string& why);
  double idle_fraction() const;  // of the time since the first request, spent waiting

  LearnerNodeOptions options_;
  core::ExperienceKind kind_;
  std::uint32_t batch_;  // per request: chunks, or transitions
  core::dds::Signal signal_;
  std::unique_ptr<core::dds::Participant> participant_;
  std::unique_ptr<core::dds::NodeLoop> loop_;
  std::unique_ptr<core::dds::Writer<msg::Parameters>> parameters_;
  // One per replay shard (one, on the unsharded topics, without shards).
  std::vector<std::unique_ptr<core::dds::Writer<msg::SampleRequest>>> requests_;
  std::vector<std::unique_ptr<core::dds::Writer<msg::Priorities>>> priorities_;
  std::unique_ptr<core::dds::Reader<msg::SampleReply>> replies_;
  std::unique_ptr<core::dds::Reader<msg::ReplayProgress>> progress_;
  std::map<std::uint32_t, std::uint32_t> replays_;  // shard -> the incarnation heard last
  struct Asked {
    std::chrono::steady_clock::time_point sent;
    std::uint32_t shard = 0;  // whose answer it waits for
  };
  std::map<std::uint64_t, Asked> outstanding_;  // by request id
  // Transitions: a batch being gathered, part by part. `live`: one of the pipeline's (not
  // replaced by a reissue): when it is done, another is asked for in its place.
  struct Batch {
    std::vector<std::uint32_t> portions;  // per shard
    std::vector<core::TransitionBatch> parts;
    std::vector<bool> have;
    std::uint32_t missing = 0;
    bool live = true;
  };
  std::map<std::uint64_t, Batch> batches_;  // by batch id, oldest first
  std::map<std::uint64_t, std::pair<std::uint64_t, std::uint32_t>> part_of_;  // request id -> (batch, shard)
  static constexpr std::size_t kMaxBatchesKept = 256;  // replaced ones whose parts may still come
  std::uint64_t next_batch_ = 0;
  std::vector<std::int64_t> shard_sizes_;  // as each shard last reported (-1: not yet)
  std::vector<bool> answered_;             // per shard: a reply came from its current life
  core::ChunkExpectation expect_;
  std::map<std::uint64_t, std::uint32_t> asked_again_;  // request ids replaced by a reissue (oldest first) -> shard
  static constexpr std::size_t kMaxAskedAgain = 1024;
  std::uint64_t reissued_ = 0, late_replies_ = 0, late_parts_dropped_ = 0, refills_ = 0;
  std::chrono::steady_clock::time_point refilled_at_{};
  double next_match_report_ = 0.0;  // loop seconds of the next "no replay yet" warning
  static constexpr std::chrono::seconds kRequestTimeout{30};
  // Transitions: no reply at all this long while asking (a 30 s reissue came and went
  // unanswered too) makes the request writers and the reply reader anew (reconnect_replay()),
  // then twice as long before the next, up to kReconnectAtMost, until a reply comes.
  static constexpr std::chrono::seconds kReconnectAfter{45};
  static constexpr std::chrono::seconds kReconnectAtMost{360};
  std::chrono::steady_clock::duration reconnect_after_ = kReconnectAfter;
  std::chrono::steady_clock::time_point last_reply_at_{};  // or the last (re)connection
  std::uint64_t reconnects_ = 0;
  // On-policy actors collect one chunk per version and then wait for the next: this long
  // without an update while asking means a chunk went missing (taken by a request of a learner
  // that has died, dropped as stale), and only a new version gets the fleet going again.
  static constexpr std::chrono::seconds kRolloutStall{10};
  std::unique_ptr<core::Model> model_;
  std::unique_ptr<RolloutLearner> rollout_learner_;
  std::unique_ptr<TransitionLearner> transition_learner_;
  std::vector<msg::Experience> waiting_chunks_;  // on-policy chunks waiting for an update
  core::Rollout rollout_;
  core::TransitionBatch batch_data_;
  std::vector<double> new_priorities_;
  core::Metrics metrics_;
  core::Moments returns_;  // the run's discounted-return moments (reward scaling)
  // version_: of the weights last published (published_ - 1).
  std::uint64_t version_ = 0, published_ = 0, updates_ = 0, next_request_ = 0;
  std::uint64_t consumed_steps_ = 0, stale_chunks_ = 0, policy_lag_ = 0;
  std::map<std::string, std::uint64_t> rejected_;
  std::unique_ptr<core::io::SnapshotStore> snapshots_;
  std::uint32_t epoch_ = 0;
  std::chrono::steady_clock::time_point next_snapshot_{};
  std::uint64_t snapshots_written_ = 0, snapshot_failures_ = 0;
  double snapshot_ms_ = 0;  // the last one's
  bool requested_ = false;
  std::chrono::steady_clock::time_point issued_at_{};
  std::chrono::steady_clock::time_point last_update_{};  // or the first request, before any
  std::chrono::steady_clock::duration first_reply_wait_ = std::chrono::seconds(1);
  std::chrono::steady_clock::time_point requested_at_{};
  double waited_before_requests_ = 0;
  // Data-parallel learners.
  std::unique_ptr<LearnerGroup> group_;
  std::vector<float> weights_;  // scratch for fingerprints
  // The weights' fingerprint for the Status, and the updates it is after; while updating_,
  // of the weights at the update's start.
  std::uint64_t fingerprint_ = 0, fingerprint_updates_ = 0;
  bool updating_ = false;
  bool coordinating_ = false;   // as of the last step
};

}  // namespace ddsrl::learner
