#include "replay/service/replay_service.hpp"

#include <array>
#include <filesystem>
#include <fstream>

#include "core/dds/wire.hpp"
#include "core/paths.hpp"
#include "core/log.hpp"
#include "core/replay_shards.hpp"

namespace ddsrl::replay {

using Clock = std::chrono::steady_clock;
namespace wire = core::dds::wire;

namespace {
// How many chunks one step takes (in one take from DDS) before it serves requests again:
// bounds the latency a burst of experience adds to sample replies (64 CartPole DQN chunks are
// about 2 ms of work), and fewer takes cost more (16: about 10% fewer chunks/s on 2 cores).
constexpr int kChunksPerStep = 64;
// Evicted transitions kept for their arrays (ExperienceIngest::add): a chunk's worth and more.
constexpr std::size_t kMaxSpare = 4096;
// Bounds on what learners may ask for: a batch, and requests waiting (per learner and in all).
constexpr std::uint32_t kMaxBatch = 1 << 16;
constexpr std::size_t kMaxWaitingPerLearner = 64, kMaxWaiting = 1024;
// After a restore, how long after the first chunk taken in chunks that ran ahead of their
// actor's resend are refused (the actors resend within about a second of seeing the restarted
// replay; an actor that never does loses only this long).
constexpr auto kResync = std::chrono::seconds(5);
// ReplayProgress goes out at least this often, so that an actor that missed the first one of a
// restarted replay still learns where to resend from.
constexpr auto kProgressEvery = std::chrono::milliseconds(500);
// With several learners, a learner whose reply could not be written (its writer's history full:
// a SIGKILLed learner's reader still matched) is not written to again for this long: each try
// blocks the loop for the writer's max_blocking_time (100 ms in the shipped profiles), and the
// other learners' replies wait meanwhile. One learner retries at every step, as it always did.
constexpr auto kReplyRetryAfter = std::chrono::milliseconds(250);
}  // namespace

ReplayService::ReplayService(ReplayServiceOptions options)
    : options_(std::move(options)), ingest_(options_.n_step, options_.gamma) {
  if (options_.learners < 1 || options_.learners > kMaxLearners) {
    throw std::invalid_argument("replay learners " + std::to_string(options_.learners) + ": must be 1.." +
                                std::to_string(kMaxLearners));
  }
  lanes_.resize(static_cast<std::size_t>(options_.learners));  // before restore(): it fills their queues
  if (options_.shards < 1 || options_.shards > core::kMaxReplayShards ||
      options_.id.index >= static_cast<std::uint32_t>(options_.shards)) {
    throw std::invalid_argument("replay shard " + std::to_string(options_.id.index) + " of " +
                                std::to_string(options_.shards) + ": the index must be below the shard count (1.." +
                                std::to_string(core::kMaxReplayShards) + ")");
  }
  for (const TableOptions& t : options_.tables) tables_.push_back(std::make_unique<Table>(t));
  if (!options_.snapshot_dir.empty()) {
    // Shards share the run's snapshot folder under names of their own.
    const std::string name = options_.shards > 1 ? "replay-shard" + std::to_string(options_.id.index) : "replay";
    store_ = std::make_unique<core::io::SnapshotStore>(options_.snapshot_dir, name);
    restore();
  }
  last_snapshot_ = Clock::now();
  participant_ = std::make_unique<core::dds::Participant>(options_.dds);
  loop_ = std::make_unique<core::dds::NodeLoop>(*participant_, options_.id, signal_);
  const int shard = options_.shards > 1 ? static_cast<int>(options_.id.index) : core::dds::kUnsharded;
  experience_ = participant_->reader<msg::Experience>(core::dds::profile::kExperienceReader, &signal_, shard);
  requests_ = participant_->reader<msg::SampleRequest>(core::dds::profile::kRequestReader, &signal_, shard);
  priorities_ = participant_->reader<msg::Priorities>(core::dds::profile::kRequestReader, &signal_, shard);
  // One learner: the replies' own topic, as before there were several. More: each its own.
  for (std::size_t k = 0; k < lanes_.size(); ++k) {
    lanes_[k].replies = participant_->writer<msg::SampleReply>(
        core::dds::profile::kReplyWriter,
        lanes_.size() == 1 ? core::dds::Subtopic{} : core::dds::Subtopic::learner(static_cast<int>(k)));
  }
  progress_ = participant_->writer<msg::ReplayProgress>(core::dds::profile::kStatusWriter);
  core::log::info() << "participant and endpoints up";
}

ReplayService::~ReplayService() {
  if (write_.valid()) write_.wait();
}

int ReplayService::run() { return loop_->run(*this); }

bool ReplayService::step() {
  msg::Priorities p;
  while (priorities_->take(p)) {
    if (p.role() != "learner" || !loop_->gate().admit(p.role(), p.index(), p.incarnation())) {
      ++rejected_["not_the_runs_learner"];
      continue;
    }
    apply_priorities(p);
  }
  msg::SampleRequest request;
  while (requests_->take(request)) {
    if (request.role() != "learner" || !loop_->gate().admit(request.role(), request.index(), request.incarnation())) {
      ++rejected_["not_the_runs_learner"];
      continue;
    }
    admit(std::move(request));
  }
  const bool more = take_experience();  // what is pending, then each chunk as it is taken
  serve_requests();
  if (sequencer_.resyncing() && first_chunk_ != Clock::time_point{} && Clock::now() - first_chunk_ > kResync) {
    sequencer_.end_resync();
    core::log::info() << "resynchronized with the actors: " << sequencer_.duplicates() << " duplicate chunks dropped, "
                      << sequencer_.ahead() << " refused until resent, " << redelivered_steps_ << " steps re-delivered";
  }
  if (store_) {
    collect_write(false);
    if (options_.snapshot_seconds > 0 &&
        Clock::now() - last_snapshot_ >= std::chrono::duration<double>(options_.snapshot_seconds)) {
      snapshot(false);
    }
  }
  publish_progress();
  // Chunks may be waiting in the reader with no new arrival to wake the loop (a full reader
  // history holds the writers back): come back at once.
  return more;
}

void ReplayService::publish_progress() {
  // Often enough that an actor's window of a few chunks never runs dry while the replay keeps
  // up; rarely enough to cost nothing (at most 500 small samples a second).
  const auto now = Clock::now();
  if (now - progress_sent_ < (progress_changed_ ? std::chrono::duration_cast<Clock::duration>(kProgressMinInterval) : kProgressEvery)) return;
  msg::ReplayProgress p;
  core::dds::stamp(options_.id, p);
  p.sequence_number(progress_sequence_++);
  wire::to_message(sequencer_.positions(), p);
  p.snapshots(store_ != nullptr);
  wire::set_durable(durable_, p);
  p.items(static_cast<long long>(items()));
  progress_->write(p, now + std::chrono::milliseconds(50));
  progress_sent_ = now;
  progress_changed_ = false;
}

void ReplayService::fill_status(msg::Status& s) {
  s.env_steps(steps_);
  wire::set_counters(counters(), s);
}

bool ReplayService::take_experience() {
  // Back-pressure: leave chunks in DDS while anything built is still waiting to go in.
  insert_pending();
  if (!pending_.empty()) return false;
  std::size_t room = kChunksPerStep;
  // The queues of all learners together are bounded (one reader takes every actor's chunks).
  if (options_.queue) room = std::min(room, options_.queue_capacity - std::min(options_.queue_capacity, queued()));
  if (room == 0) return false;
  // One take of up to `room` chunks: the reader's lock once, not once per chunk. Each chunk's
  // transitions go in before the next (what the rate limiter refuses waits in pending_: at
  // most this batch's).
  const std::size_t taken = experience_->take_each(room, [this](msg::Experience& chunk, std::chrono::system_clock::time_point sent) {
    intake_latency_ms_.add(std::chrono::duration<double, std::milli>(std::chrono::system_clock::now() - sent).count());
    take_in(chunk);
    insert_pending();
  });
  return taken == room;  // more may be waiting
}

void ReplayService::take_in(msg::Experience& chunk) {
  if (chunk.role() != "actor" || !loop_->gate().admit(chunk.role(), chunk.index(), chunk.incarnation())) {
    ++rejected_["duplicate_sender"];  // another process speaks for this actor index
    return;
  }
  if (core::shard_of(chunk.index(), options_.shards) != options_.id.index) {
    ++rejected_["wrong_shard"];  // an actor of another shard: its stream is that shard's
    return;
  }
  // Taken in, valid or not: the sender may go on (pacing is flow control, not acceptance).
  // Resends after a restart: what the replay holds already is dropped, what ran ahead of a
  // resend waits for it (replay/chunk_sequencer.hpp).
  if (first_chunk_ == Clock::time_point{}) first_chunk_ = Clock::now();
  const std::uint64_t missing = sequencer_.missing_chunks();
  const ChunkSequencer::Verdict verdict =
      sequencer_.admit(chunk.index(), chunk.incarnation(), chunk.chunk_number(), chunk.resend() != 0);
  if (verdict != ChunkSequencer::Verdict::kTake) return;
  missing_steps_ += (sequencer_.missing_chunks() - missing) * chunk.reward().size();
  progress_changed_ = true;
  const std::string why = core::validate_chunk(wire::view_of(chunk), options_.expect);
  if (!why.empty()) {
    ++rejected_[why];
    return;
  }
  accept(chunk);
}

void ReplayService::accept(msg::Experience& c) {
  if (c.resend() != 0) {
    ++resent_chunks_;
    if (c.resend() == 2) {  // an earlier replay had taken it in: a re-delivery
      ++redelivered_chunks_;
      redelivered_steps_ += c.reward().size();
    }
  }
  ++chunks_;
  ++chunks_from_[c.index()];
  steps_ += c.reward().size();
  if (options_.queue) {
    // The caller's buffer is refilled by the next take.
    Lane& lane = lanes_[lane_of_actor(c.index())];
    lane.queue.push_back({arrivals_++, std::move(c)});
    // With several learners no lane holds more than its share of the queue: a learner that is
    // down (its actors still collecting) would otherwise fill the queue and stop the intake
    // of every other learner's actors. Its oldest, stalest chunks go first.
    const std::size_t share = std::max<std::size_t>(1, options_.queue_capacity / lanes_.size());
    if (lanes_.size() > 1 && lane.queue.size() > share) {
      lane.queue.pop_front();
      ++queue_evicted_;
    }
    return;
  }
  ready_.clear();
  ingest_.add(wire::view_of(c), ready_, &spare_);
  for (Transition& t : ready_) pending_.push_back(std::move(t));
}

void ReplayService::insert_pending() {
  while (!pending_.empty()) {
    while (pending_table_ < tables_.size()) {
      // Every table but the last gets a copy; the last takes the item itself.
      Table& table = *tables_[pending_table_];
      const bool inserted = pending_table_ + 1 == tables_.size() ? table.try_move_in(pending_.front())
                                                                 : table.try_insert(pending_.front());
      if (!inserted) return;
      ++pending_table_;
    }
    // What the last table evicted for it: arrays for the next transitions to be built in.
    if (pending_.front().obs.capacity() > 0 && spare_.size() < kMaxSpare) spare_.push_back(std::move(pending_.front()));
    pending_.pop_front();
    pending_table_ = 0;
  }
}

std::size_t ReplayService::lane_of_learner(std::uint32_t index) const {
  return lanes_.size() == 1 ? 0 : static_cast<std::size_t>(index);  // admit() refused an index beyond
}

std::size_t ReplayService::lane_of_actor(std::uint32_t actor) const { return actor % lanes_.size(); }

std::size_t ReplayService::queued() const {
  std::size_t n = 0;
  for (const Lane& lane : lanes_) n += lane.queue.size();
  return n;
}

std::size_t ReplayService::waiting() const {
  std::size_t n = 0;
  for (const Lane& lane : lanes_) n += lane.waiting.size();
  return n;
}

bool ReplayService::reply(Lane& lane, const msg::SampleRequest& r, msg::SampleReply& out) {
  core::dds::stamp(options_.id, out);
  out.request_id(r.request_id());
  out.learner_index(r.index());
  out.learner_incarnation(r.incarnation());
  out.table(r.table());
  out.obs_dim(static_cast<std::uint32_t>(options_.expect.obs_dim));
  out.action_dim(static_cast<std::uint32_t>(options_.expect.action_dim));
  if (!lane.replies->write(out, Clock::now())) {
    ++reply_retries_;
    ++lane.retries;
    lane.retry_at = Clock::now() + kReplyRetryAfter;
    return false;
  }
  ++requests_served_;
  ++lane.served;
  return true;
}

std::string ReplayService::request_problem(const msg::SampleRequest& r) const {
  if (r.run() != options_.expect.run) return "wrong_run";
  // A learner the run does not have would have no reply topic (one learner: any index is it).
  if (lanes_.size() > 1 && r.index() >= lanes_.size()) return "unknown_learner";
  if (r.batch_size() == 0 || r.batch_size() > kMaxBatch) return "bad_batch_size";
  if (r.table() == "queue") {
    if (!options_.queue) return "unknown_table";
    return r.batch_size() > options_.queue_capacity ? "unservable_batch" : "";
  }
  for (const auto& t : tables_) {
    if (t->options().name != r.table()) continue;
    // A batch the table or its rate limiter could never admit would block every later request.
    const RateLimiterOptions& limit = t->options().rate_limiter;
    if (r.batch_size() > t->options().capacity ||
        (limit.samples_per_insert > 0 && r.batch_size() > 2 * limit.error_buffer)) {
      return "unservable_batch";
    }
    return "";
  }
  return "unknown_table";
}

void ReplayService::admit(msg::SampleRequest request) {
  if (const std::string why = request_problem(request); !why.empty()) {
    ++rejected_["request_" + why];
    return;
  }
  std::deque<msg::SampleRequest>& waiting_here = lanes_[lane_of_learner(request.index())].waiting;
  // A learner's restart supersedes what its earlier incarnation asked for.
  const auto superseded = std::erase_if(waiting_here, [&](const msg::SampleRequest& w) {
    return w.index() == request.index() && w.incarnation() != request.incarnation();
  });
  if (superseded > 0) rejected_["request_superseded"] += superseded;
  std::size_t mine = 0;
  for (const msg::SampleRequest& w : waiting_here) mine += w.index() == request.index();
  if (mine >= kMaxWaitingPerLearner || waiting() >= kMaxWaiting) {
    ++rejected_["request_too_many_waiting"];
    return;
  }
  waiting_here.push_back(std::move(request));
}

void ReplayService::serve_requests() {
  // Each lane is held back by what is its own only; the others go on. One request of each lane
  // in turn: the tables' rate limiters are shared, and no learner is first for good.
  const std::size_t n = lanes_.size();
  std::array<bool, kMaxLearners> open{};
  std::size_t left = 0;
  for (std::size_t k = 0; k < n; ++k) left += open[k] = lane_ready(lanes_[k]);
  for (std::size_t k = next_lane_; left > 0; k = (k + 1) % n) {
    if (open[k] && !serve_front(lanes_[k])) {
      open[k] = false;
      --left;
    }
  }
  next_lane_ = (next_lane_ + 1) % n;
}

bool ReplayService::lane_ready(Lane& lane) {
  // A reply written before the learner's reader matched would be lost (volatile topic).
  if (lane.replies->matched() == 0) return false;
  // A reply not written a moment ago: the others' turn until it may be tried again.
  if (lanes_.size() > 1 && Clock::now() < lane.retry_at) return false;
  if (lane.unsent) {
    if (!lane.replies->write(*lane.unsent, Clock::now())) {
      ++reply_retries_;
      ++lane.retries;
      lane.retry_at = Clock::now() + kReplyRetryAfter;
      return false;
    }
    ++requests_served_;
    ++lane.served;
    lane.unsent.reset();
  }
  // Requests of a learner that has since died (the launcher's Roster lists its restart) or
  // been taken over: its reply would go to a reader nobody reads, and for a queue take
  // chunks the living learner needs.
  const auto superseded = std::erase_if(lane.waiting, [&](const msg::SampleRequest& w) {
    return !loop_->gate().still_trusted(w.role(), w.index(), w.incarnation());
  });
  if (superseded > 0) rejected_["request_superseded"] += superseded;
  return true;
}

bool ReplayService::serve_front(Lane& lane) {
  if (lane.waiting.empty()) return false;
  msg::SampleRequest& r = lane.waiting.front();
  if (r.table() == "queue" && options_.queue) {
    if (lane.queue.empty()) return false;  // long poll: answered when a chunk of its actors arrives
    msg::SampleReply out;
    std::vector<std::uint64_t> arrivals;
    while (!lane.queue.empty() && out.chunks().size() < r.batch_size()) {
      arrivals.push_back(lane.queue.front().arrival);
      out.chunks().push_back(std::move(lane.queue.front().chunk));
      lane.queue.pop_front();
    }
    out.table_size(static_cast<long long>(lane.queue.size()));  // what is left for this learner
    if (!reply(lane, r, out)) {
      // Not written: the chunks go back where they were, the request stays first in line.
      for (std::size_t j = out.chunks().size(); j-- > 0;) lane.queue.push_front({arrivals[j], std::move(out.chunks()[j])});
      return false;
    }
    lane.waiting.pop_front();
    return true;
  }
  Table* table = nullptr;
  for (auto& t : tables_) {
    if (t->options().name == r.table()) table = t.get();
  }
  if (table == nullptr) {
    ++rejected_["unknown_table"];
    lane.waiting.pop_front();
    return true;
  }
  sampled_.clear();
  if (!table->try_sample(r.batch_size(), sampled_)) return false;  // the rate limiter says wait
  msg::SampleReply out;
  wire::to_reply(sampled_, options_.expect.obs_dim, options_.expect.action_dim, out);
  out.table_size(static_cast<long long>(table->size()));
  const bool sent = reply(lane, r, out);
  lane.waiting.pop_front();
  if (!sent) {
    lane.unsent = std::move(out);
    return false;
  }
  return true;
}

void ReplayService::apply_priorities(const msg::Priorities& p) {
  if (p.run() != options_.expect.run || p.keys().size() != p.values().size()) {
    ++rejected_["bad_priorities"];
    return;
  }
  for (auto& t : tables_) {
    if (t->options().name != p.table()) continue;
    try {
      t->update_priorities(std::vector<core::Key>(p.keys().begin(), p.keys().end()), p.values());
    } catch (const std::invalid_argument&) {
      ++rejected_["bad_priorities"];
    }
    return;
  }
  ++rejected_["unknown_table"];
}

std::string ReplayService::checkpoint(const std::string& path) {
  std::string why;
  const std::filesystem::path folder = std::filesystem::path(options_.run_folder) / "checkpoints";
  const std::filesystem::path base = core::confined_path(folder, path, why);
  if (base.empty()) return why;
  if (std::string why = core::make_confined_folders(folder, base); !why.empty()) return why;
  if (store_) {
    if (std::string why = snapshot(true); !why.empty()) return why;
  }
  const std::string shard = options_.shards > 1 ? ".shard-" + std::to_string(options_.id.index) : "";
  for (auto& t : tables_) {
    const std::string file = base.string() + shard + "." + t->options().name + ".table";
    std::ofstream out(file, std::ios::binary);
    t->save(out);
    if (!out) return "could not write " + file;
  }
  return "";
}

core::Metrics ReplayService::counters() const {
  core::Metrics c;
  const auto add = [&c](const std::string& name, double value) { c.push_back({name, value}); };
  add("chunks", static_cast<double>(chunks_));
  add("steps", static_cast<double>(steps_));
  add("requests_served", static_cast<double>(requests_served_));
  add("reply_retries", static_cast<double>(reply_retries_));
  add("requests_waiting", static_cast<double>(waiting()));
  add("stream_breaks", static_cast<double>(ingest_.stream_breaks()));
  // Send to take of the last chunks (the writers' source timestamps: the same host, or hosts
  // whose clocks are synced).
  if (intake_latency_ms_.size() > 0) {
    add("intake_latency_p50_ms", intake_latency_ms_.percentile(0.5));
    add("intake_latency_p99_ms", intake_latency_ms_.percentile(0.99));
  }
  for (const auto& [actor, n] : chunks_from_) add("chunks_from." + std::to_string(actor), static_cast<double>(n));
  add("pending", static_cast<double>(pending_.size()));
  // What a restart restored and had re-delivered, and what never arrived (launcher: transitions
  // lost = steps accepted before the death - restored_steps - redelivered_steps).
  add("restored", restored_ ? 1 : 0);
  add("restored_steps", static_cast<double>(restored_steps_));
  add("restored_chunks", static_cast<double>(restored_chunks_));
  add("restored_items", static_cast<double>(restored_items_));
  add("restore_ms", restore_ms_);
  add("restore_skipped", static_cast<double>(restore_skipped_));
  add("redelivered_steps", static_cast<double>(redelivered_steps_));
  add("redelivered_chunks", static_cast<double>(redelivered_chunks_));
  add("resent_chunks", static_cast<double>(resent_chunks_));
  add("duplicate_chunks", static_cast<double>(sequencer_.duplicates()));
  add("ahead_chunks", static_cast<double>(sequencer_.ahead()));
  add("missing_chunks", static_cast<double>(sequencer_.missing_chunks()));
  add("missing_steps", static_cast<double>(missing_steps_));
  add("resyncing", sequencer_.resyncing() ? 1 : 0);
  if (store_) {
    add("snapshot.count", static_cast<double>(snapshots_));
    add("snapshot.failures", static_cast<double>(snapshot_failures_));
    add("snapshot.pause_ms", pause_ms_);
    add("snapshot.pause_max_ms", pause_max_ms_);
    add("snapshot.write_ms", write_ms_);
    add("snapshot.bytes", static_cast<double>(snapshot_bytes_));
    add("snapshot.steps", static_cast<double>(snapshot_steps_));  // what the newest written one holds
    add("snapshot.items", static_cast<double>(snapshot_items_));
  }
  std::uint64_t rejected = 0;
  for (const auto& [why, n] : rejected_) {
    add("rejected_" + why, static_cast<double>(n));
    rejected += n;
  }
  add("rejected", static_cast<double>(rejected));
  // Per learner of several (one learner's are the totals): what was served, what waits, whether
  // its reader is matched (0: its requests wait for it), its queue. Not summed with an earlier
  // incarnation's, unlike requests_served.
  if (lanes_.size() > 1) {
    for (std::size_t k = 0; k < lanes_.size(); ++k) {
      const Lane& lane = lanes_[k];
      const std::string at = "learner." + std::to_string(k) + ".";
      add(at + "requests_served", static_cast<double>(lane.served));
      add(at + "requests_waiting", static_cast<double>(lane.waiting.size()));
      add(at + "reply_retries", static_cast<double>(lane.retries));
      add(at + "matched", static_cast<double>(lane.replies ? lane.replies->matched() : 0));
      if (options_.queue) add(at + "queue", static_cast<double>(lane.queue.size()));
    }
    if (options_.queue) add("queue_evicted", static_cast<double>(queue_evicted_));
  }
  std::size_t size = queued();
  for (const auto& t : tables_) {
    size = std::max(size, t->size());
    add("table_" + t->options().name + ".size", static_cast<double>(t->size()));
    add("table_" + t->options().name + ".inserts", static_cast<double>(t->inserts()));
    add("table_" + t->options().name + ".samples", static_cast<double>(t->samples()));
  }
  add("size", static_cast<double>(size));
  return c;
}

}  // namespace ddsrl::replay
