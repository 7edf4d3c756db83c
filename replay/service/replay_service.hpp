// `ddsrl replay`: the replay tables served over DDS (DESIGN.md, "The shape"), the DDS adapter
// around replay/'s classes. Experience chunks from any number of actors are validated
// (replay/chunk_validator) and either turned into n-step transitions per (actor, env) stream
// (replay/experience_ingest) and inserted into every transition table (uniform or
// prioritized), or, for on-policy runs, queued whole. Sample requests are answered in arrival
// order (each learner's, when there are several) as the tables' rate limiters allow;
// priorities are applied as they come.
//
// Back-pressure instead of loss: while a table's rate limiter refuses inserts (or the on-policy
// queue is full), the service stops taking experience from DDS, so reliable KEEP_ALL writers
// (default.xml) make actors wait; and whatever the transport, it publishes ReplayProgress (the
// newest chunk it took from each actor), on which actors pace themselves, so a lossy profile
// paces them too. Requests that cannot be served yet stay queued; nothing blocks the loop, so
// inserts and samples can never wait on each other.
//
// Data-parallel learners (`learners` above 1, fleet.learners): each learner has its own reply
// topic (ddsrl/sample_reply/learner-k, core/dds Subtopic::learner), so a reply reaches only the
// learner that asked, and everything that can hold a learner's requests back is its own: its
// reader not matched yet, its reply that could not be written, its empty on-policy queue. The
// learners are served in turn, one request each, so none is held back by another's waiting
// request. Transition tables are shared (each learner samples its own batches; the rate
// limiters count every learner's samples); on-policy, learner k gets the rollouts of actors i
// with i % learners == k only, from a queue of its own (data-parallel PPO needs each learner's
// rollouts of its own actors), the queues bounded together by queue_capacity (one reader
// takes every actor's chunks in the order they come, so a full queue stops them all: the
// capacity must hold what every learner's actors may send ahead while the learners wait for
// each other). The Status counts per learner k: learner.<k>.requests_served (this
// incarnation's), .requests_waiting, .reply_retries, .matched (its reader; 0 holds its
// requests back) and, on-policy, .queue (its chunks queued); with one learner only the totals.
//
// Durable (with a snapshot folder): the service snapshots everything it holds (every table
// exactly, the n-step streams, transitions built but not yet inserted, queued on-policy chunks,
// the newest chunk taken in per actor, its counters) through core/io's SnapshotStore
// (<folder>/replay-<sequence>.snap, the newest two kept): every snapshot_seconds, on a Control
// checkpoint and when it stops (SIGTERM, a stop Control). The loop pauses only to encode the
// snapshot into memory (tables are copied out under their lock); the file is written, fsync'd
// and renamed on a thread of its own. ReplayProgress's `durable` positions, up to which actors
// may forget their chunks, are those of the older of the two snapshots kept: when the newest
// turns out corrupt and the previous one is restored, the actors still hold what it lacks. At start the service
// restores the newest snapshot that verifies (each newer one it skips is logged with the file,
// section and reason) and resynchronizes with the actors (replay/chunk_sequencer.hpp): they
// resend what they kept beyond its positions, duplicates are dropped, chunks that ran ahead of
// a resend are refused until it arrives. Its Status says what was restored, re-delivered and
// missing, so the launcher can count what a restart lost.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <future>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/dds/node.hpp"
#include "core/dds/participant.hpp"
#include "core/metrics.hpp"
#include "core/recent_samples.hpp"
#include "core/chunk_validator.hpp"
#include "core/io/snapshot_store.hpp"
#include "replay/chunk_sequencer.hpp"
#include "replay/experience_ingest.hpp"
#include "replay/table.hpp"

namespace ddsrl::replay {

// The most learners one replay serves (ReplayServiceOptions::learners): a reply writer each.
inline constexpr int kMaxLearners = 8;

struct ReplayServiceOptions {
  core::dds::ParticipantOptions dds;
  core::dds::NodeId id;  // role "replay"; its index is its shard
  // Replay shards (core/replay_shards.hpp): with more than one, this service is shard id.index
  // of `shards`: it reads the experience, requests and priorities of its own shard's topics,
  // and snapshots and checkpoints under names of its own.
  int shards = 1;
  // Data-parallel learners (1..kMaxLearners, see above). 1: one reply writer on
  // ddsrl/sample_reply, a request of any learner index answered. More: learner k's replies on
  // ddsrl/sample_reply/learner-k, a request of an index >= learners refused
  // (rejected_request_unknown_learner), and on-policy, learner k served the chunks of actors
  // i % learners == k.
  int learners = 1;
  core::ChunkExpectation expect;
  // Transition tables, each fed every transition (names must be unique).
  std::vector<TableOptions> tables;
  int n_step = 1;
  float gamma = 0.99f;
  // On-policy: a FIFO queue of whole rollout chunks, served to learners as table "queue".
  bool queue = false;
  std::size_t queue_capacity = 64;  // chunks; a full queue stops taking experience
  // Checkpoints a Control asks for go to <run_folder>/checkpoints/<path>, nowhere else.
  std::string run_folder = ".";
  // Snapshots: restored from and written to this folder ("": none), every snapshot_seconds
  // (0: only on a Control checkpoint and when stopping).
  std::string snapshot_dir;
  double snapshot_seconds = 10;
};

class ReplayService final : public core::dds::NodeWork {
  using Clock = std::chrono::steady_clock;
  // ReplayProgress goes out at most this often while it changes (at most 500 samples/s).
  static constexpr std::chrono::milliseconds kProgressMinInterval{2};

 public:
  // Creates the tables, restores the newest usable snapshot, then creates the participant and
  // its endpoints (with learners above 1, a reply writer per learner). Throws DdsError, or
  // std::invalid_argument for a shard index not below `shards`, `learners` outside
  // 1..kMaxLearners (naming it), or a table configuration Table refuses.
  explicit ReplayService(ReplayServiceOptions options);
  ~ReplayService() override;

  // Serves until core::stop_requested() or a "stop" Control. Returns 0.
  int run();

  // core::dds::NodeWork.
  bool step() override;
  std::string state() const override { return "ready"; }
  // New progress is due: actors that paced themselves wait for it (publish_progress).
  Clock::time_point wake_by() const override {
    return progress_changed_ ? progress_sent_ + kProgressMinInterval : Clock::time_point::max();
  }
  void fill_status(msg::Status& status) override;
  std::string checkpoint(const std::string& path) override;
  void finish() override;

 private:
  // What a snapshot's decoding produced, committed only once all of it decoded
  // (replay_snapshot.cpp).
  struct Restored;
  // Restores the newest snapshot that verifies, logging every one skipped; false when none.
  bool restore();
  void decode(const core::io::SnapshotFile& file, Restored& out) const;
  // Encodes the state into a snapshot file in memory (the loop's pause).
  std::vector<std::uint8_t> encode() const;
  // Starts writing a snapshot on the writer thread; `wait`: waits for the one in flight first
  // and for this one too. Returns "" or why it could not be written (wait only).
  std::string snapshot(bool wait);
  // Collects a finished write: new durable positions, or the failure logged.
  void collect_write(bool wait);
  // A queued on-policy chunk and when it came (its number in the order of arrival over every
  // learner's queue: a snapshot keeps that order, whichever queues the restore routes it into).
  struct Queued {
    std::uint64_t arrival = 0;
    msg::Experience chunk;
  };
  // What the service keeps per learner (one lane for all learners when options_.learners is 1).
  struct Lane {
    std::unique_ptr<core::dds::Writer<msg::SampleReply>> replies;  // on the learner's own topic
    std::deque<Queued> queue;                  // on-policy: its actors' chunks, oldest first
    std::deque<msg::SampleRequest> waiting;    // admitted, in arrival order
    // A table's reply that could not be written: sent again before any other of this lane's.
    // (A queue's reply is not kept here: its chunks go back to the queue, so a snapshot still
    // holds them.)
    std::optional<msg::SampleReply> unsent;
    // After a reply not written, with several learners: when this lane may write again.
    Clock::time_point retry_at{};
    std::uint64_t served = 0, retries = 0;  // this incarnation's
  };
  // The lane that answers learner `index`'s requests (0 when there is one lane) and that queues
  // actor `actor`'s chunks (actor % learners).
  std::size_t lane_of_learner(std::uint32_t index) const;
  std::size_t lane_of_actor(std::uint32_t actor) const;
  // On-policy chunks queued, over every lane.
  std::size_t queued() const;
  // Requests waiting, over every lane.
  std::size_t waiting() const;
  // Transitions held: in every table (the largest), or chunks queued.
  std::uint64_t items() const;
  // Takes up to kChunksPerStep chunks; true when it took that many (more may be waiting).
  bool take_experience();
  // One chunk taken from DDS: the sender's identity, its place in the stream, its validity.
  void take_in(msg::Experience& chunk);
  void accept(msg::Experience& chunk);  // may move the chunk out
  void insert_pending();
  // Answers what can be answered now: the lanes in turn, one request each (starting one lane
  // further at every call), until every lane is held back or has nothing left to serve.
  void serve_requests();
  // Whether `lane` may be served now: its learner's reader matched (a reply written before it
  // did would be lost: the topic is volatile), with several learners no reply of its failed
  // to be written in the last 250 ms (kReplyRetryAfter), and its unsent reply, if any, written
  // now. Drops its requests of learners that have since died or been taken over.
  bool lane_ready(Lane& lane);
  // Serves `lane`'s oldest request; true when it went (answered, or dropped) and the next may
  // follow, false when it must wait (nothing queued for it, the rate limiter, a reply not
  // written) or there is none.
  bool serve_front(Lane& lane);
  // Why a request can never be served ("" when it can): its run, learner index, table, batch
  // size.
  std::string request_problem(const msg::SampleRequest& r) const;
  // Queues a request that can be served in its learner's lane, within the bounds on waiting
  // requests (per learner index, and in all).
  void admit(msg::SampleRequest request);
  // Stamps `reply` as the answer to `request` and tries once to write it on `lane`'s writer
  // (the writer's max_blocking_time, no retries: the loop must go on taking experience). False
  // when the writer's history is full, which happens while a SIGKILLed learner's reader is
  // still matched (it never acknowledges, until its lease runs out): the caller keeps what it
  // sent.
  bool reply(Lane& lane, const msg::SampleRequest& request, msg::SampleReply& reply);
  void apply_priorities(const msg::Priorities& p);
  void publish_progress();
  core::Metrics counters() const;

  ReplayServiceOptions options_;
  core::dds::Signal signal_;
  std::unique_ptr<core::dds::Participant> participant_;
  std::unique_ptr<core::dds::NodeLoop> loop_;
  std::unique_ptr<core::dds::Reader<msg::Experience>> experience_;
  std::unique_ptr<core::dds::Reader<msg::SampleRequest>> requests_;
  std::unique_ptr<core::dds::Reader<msg::Priorities>> priorities_;
  std::unique_ptr<core::dds::Writer<msg::ReplayProgress>> progress_;
  std::vector<std::unique_ptr<Table>> tables_;
  std::deque<Transition> pending_;  // built but not yet inserted into every table
  std::size_t pending_table_ = 0;   // tables_[0..pending_table_) already hold pending_.front()
  std::vector<Lane> lanes_;        // options_.learners of them
  std::size_t next_lane_ = 0;      // the lane serve_requests starts with
  std::uint64_t arrivals_ = 0;     // on-policy chunks queued so far (Queued::arrival)
  std::uint64_t queue_evicted_ = 0;  // several learners: a lane's oldest past its share of the queue
  std::uint64_t reply_retries_ = 0;
  ExperienceIngest ingest_;
  std::vector<Transition> ready_;
  std::vector<Transition> spare_;  // evicted items whose arrays new transitions reuse
  std::vector<SampledItem> sampled_;
  std::map<std::string, std::uint64_t> rejected_;
  std::map<std::uint32_t, std::uint64_t> chunks_from_;  // accepted, per actor index
  ChunkSequencer sequencer_;  // newest taken in, per actor index
  bool progress_changed_ = true;
  std::chrono::steady_clock::time_point progress_sent_{};
  std::uint64_t progress_sequence_ = 0;
  std::uint64_t chunks_ = 0, steps_ = 0, requests_served_ = 0, missing_steps_ = 0;
  core::RecentSamples intake_latency_ms_{1024};  // of the last chunks taken

  // Snapshots and what a restart restored and had re-delivered (this incarnation).
  std::unique_ptr<core::io::SnapshotStore> store_;
  // durable_: positions of the older snapshot kept; newest_written_: of the newest one;
  // writing_: of the one being written.
  std::vector<core::ChunkHeader> durable_, newest_written_, writing_positions_;
  std::uint64_t writing_steps_ = 0, writing_items_ = 0, snapshot_steps_ = 0, snapshot_items_ = 0;
  struct Written {
    std::string error;  // "" when on disk
    double ms = 0;      // writing, fsync and rename
    std::uint64_t bytes = 0;
  };
  std::future<Written> write_;  // the write in flight
  Clock::time_point last_snapshot_{}, first_chunk_{};
  std::uint64_t snapshots_ = 0, snapshot_failures_ = 0, snapshot_bytes_ = 0;
  double pause_ms_ = 0, pause_max_ms_ = 0, write_ms_ = 0;
  bool restored_ = false;
  std::uint64_t restored_steps_ = 0, restored_chunks_ = 0, restored_items_ = 0, restore_skipped_ = 0;
  double restore_ms_ = 0;
  std::uint64_t redelivered_steps_ = 0, redelivered_chunks_ = 0, resent_chunks_ = 0;
};

}  // namespace ddsrl::replay
