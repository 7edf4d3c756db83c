// ReplayService's snapshots (replay_service.hpp, "Durable"), apart from replay_service.cpp
// because they are as long as the serving. A snapshot is one core/io snapshot file of kind
// "replay-service" with the sections
//   service    u32 layout (1), string run, u64 obs_dim, u64 action_dim, bool queue,
//              u64 chunks, steps, requests_served, missing_steps; u64 count and per reason
//              string, u64 (rejected); u64 count and per actor u32, u64 (chunks accepted);
//              u64 count and the table names
//   sequencer  ChunkSequencer::save (the newest chunk taken in per actor, missing chunks)
//   ingest     ExperienceIngest::save (the n-step streams)
//   pending    u64 tables the front transition is already in, u64 count, per transition
//              floats obs, floats action, f32 reward, floats next_obs, f32 discount
//   queue      u64 count, per on-policy chunk its Experience fields in IDL order, in the order
//              the chunks arrived over every learner's queue; a restore routes each to learner
//              (actor index % learners)'s queue, so a snapshot restores under any `learners`
//   table.<name>  Table::save, one per table
// and is restored only whole: a snapshot of another run, shape or table configuration is
// refused (and the previous one tried), never half applied.
#include <algorithm>
#include <thread>

#include "core/dds/wire.hpp"
#include "core/log.hpp"
#include "replay/service/replay_service.hpp"

namespace ddsrl::replay {
namespace {

constexpr std::uint32_t kLayout = 1;
constexpr const char* kKind = "replay-service";
constexpr std::size_t kMaxCount = std::size_t(1) << 40;  // the reader bounds every count by the bytes left anyway

double ms_since(std::chrono::steady_clock::time_point from) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - from).count();
}

void write_transition(core::io::Writer& w, const Transition& t) {
  w.floats(t.obs);
  w.floats(t.action);
  w.f32(t.reward);
  w.floats(t.next_obs);
  w.f32(t.discount);
}

Transition read_transition(core::io::Reader& r) {
  Transition t;
  t.obs = r.floats("pending obs", 1 << 20);
  t.action = r.floats("pending action", 1 << 20);
  t.reward = r.finite_f32("pending reward");
  t.next_obs = r.floats("pending next_obs", 1 << 20);
  t.discount = r.finite_f32("pending discount");
  return t;
}

template <class T>
std::span<const T> span_of(const std::vector<T>& v) {
  return {v.data(), v.size()};
}

void write_chunk(core::io::Writer& w, const msg::Experience& c) {
  w.string(c.run());
  w.string(c.role());
  w.u32(c.index());
  w.u32(c.incarnation());
  w.u64(c.chunk_number());
  w.u64(c.policy_version());
  w.u32(c.obs_dim());
  w.u32(c.action_dim());
  w.u32(c.steps());
  w.u32(c.envs());
  w.u32s(span_of(c.env_index()));
  for (const auto* f : {&c.obs(), &c.action(), &c.reward(), &c.next_obs()}) w.floats(span_of(*f));
  w.u8s(span_of(c.terminated()));
  w.u8s(span_of(c.truncated()));
  for (const auto* f : {&c.log_prob(), &c.value(), &c.bootstrap_value(), &c.last_value(), &c.last_obs()}) {
    w.floats(span_of(*f));
  }
  w.f64(c.obs_count());
  w.doubles(span_of(c.obs_mean()));
  w.doubles(span_of(c.obs_var()));
  w.f64(c.return_count());
  w.f64(c.return_mean());
  w.f64(c.return_var());
  w.u8(c.resend());
}

msg::Experience read_chunk(core::io::Reader& r) {
  msg::Experience c;
  c.run(r.string("queue run", 256));
  c.role(r.string("queue role", 64));
  c.index(r.u32("queue index"));
  c.incarnation(r.u32("queue incarnation"));
  c.chunk_number(r.u64("queue chunk number"));
  c.policy_version(r.u64("queue policy version"));
  c.obs_dim(r.u32("queue obs_dim"));
  c.action_dim(r.u32("queue action_dim"));
  c.steps(r.u32("queue steps"));
  c.envs(r.u32("queue envs"));
  c.env_index(r.u32s("queue env_index", kMaxCount));
  c.obs(r.floats("queue obs", kMaxCount));
  c.action(r.floats("queue action", kMaxCount));
  c.reward(r.floats("queue reward", kMaxCount));
  c.next_obs(r.floats("queue next_obs", kMaxCount));
  c.terminated(r.u8s("queue terminated", kMaxCount));
  c.truncated(r.u8s("queue truncated", kMaxCount));
  c.log_prob(r.floats("queue log_prob", kMaxCount));
  c.value(r.floats("queue value", kMaxCount));
  c.bootstrap_value(r.floats("queue bootstrap_value", kMaxCount));
  c.last_value(r.floats("queue last_value", kMaxCount));
  c.last_obs(r.floats("queue last_obs", kMaxCount));
  c.obs_count(r.f64("queue obs_count"));
  c.obs_mean(r.doubles("queue obs_mean", kMaxCount));
  c.obs_var(r.doubles("queue obs_var", kMaxCount));
  c.return_count(r.f64("queue return_count"));
  c.return_mean(r.f64("queue return_mean"));
  c.return_var(r.f64("queue return_var"));
  c.resend(r.u8("queue resend"));
  return c;
}

}  // namespace

struct ReplayService::Restored {
  std::uint64_t chunks = 0, steps = 0, requests_served = 0, missing_steps = 0;
  std::map<std::string, std::uint64_t> rejected;
  std::map<std::uint32_t, std::uint64_t> chunks_from;
  ChunkSequencer sequencer;
  std::unique_ptr<ExperienceIngest> ingest;
  std::size_t pending_table = 0;
  std::deque<Transition> pending;
  std::vector<msg::Experience> queue;  // in arrival order
  std::vector<std::unique_ptr<Table>> tables;
};

std::vector<std::uint8_t> ReplayService::encode() const {
  core::io::SnapshotBuilder file(kKind);
  core::io::Writer& s = file.section("service");
  s.u32(kLayout);
  s.string(options_.expect.run);
  s.u64(static_cast<std::uint64_t>(options_.expect.obs_dim));
  s.u64(static_cast<std::uint64_t>(options_.expect.action_dim));
  s.boolean(options_.queue);
  for (std::uint64_t v : {chunks_, steps_, requests_served_, missing_steps_}) s.u64(v);
  s.u64(rejected_.size());
  for (const auto& [why, n] : rejected_) {
    s.string(why);
    s.u64(n);
  }
  s.u64(chunks_from_.size());
  for (const auto& [actor, n] : chunks_from_) {
    s.u32(actor);
    s.u64(n);
  }
  s.u64(tables_.size());
  for (const auto& t : tables_) s.string(t->options().name);
  sequencer_.save(file.section("sequencer"));
  ingest_.save(file.section("ingest"));
  core::io::Writer& p = file.section("pending");
  p.u64(pending_table_);
  p.u64(pending_.size());
  for (const Transition& t : pending_) write_transition(p, t);
  core::io::Writer& q = file.section("queue");
  // Every learner's queue in one list, as the chunks arrived (one learner's queue is that order).
  std::vector<const Queued*> queued_chunks;
  for (const Lane& lane : lanes_) {
    for (const Queued& c : lane.queue) queued_chunks.push_back(&c);
  }
  std::sort(queued_chunks.begin(), queued_chunks.end(), [](const Queued* a, const Queued* b) { return a->arrival < b->arrival; });
  q.u64(queued_chunks.size());
  for (const Queued* c : queued_chunks) write_chunk(q, c->chunk);
  for (const auto& t : tables_) t->save(file.section("table." + t->options().name));
  return file.finish();
}

void ReplayService::decode(const core::io::SnapshotFile& file, Restored& out) const {
  core::io::Reader s = file.section("service");
  if (const std::uint32_t layout = s.u32("layout"); layout != kLayout) {
    s.fail("layout", "layout " + std::to_string(layout) + ", this replay reads " + std::to_string(kLayout));
  }
  const std::string run = s.string("run", 256);
  const std::uint64_t obs = s.u64("obs_dim"), action = s.u64("action_dim");
  const bool queue = s.boolean("queue");
  if (run != options_.expect.run || obs != static_cast<std::uint64_t>(options_.expect.obs_dim) ||
      action != static_cast<std::uint64_t>(options_.expect.action_dim) ||
      queue != options_.queue) {
    s.fail("run", "a snapshot of run '" + run + "' (obs " + std::to_string(obs) + ", action " + std::to_string(action) +
                      (queue ? ", queue" : ", tables") + "), not of this run's replay");
  }
  out.chunks = s.u64("chunks");
  out.steps = s.u64("steps");
  out.requests_served = s.u64("requests_served");
  out.missing_steps = s.u64("missing_steps");
  for (std::size_t i = 0, n = s.count("rejected", 9, 4096); i < n; ++i) {
    std::string why = s.string("rejected reason", 256);
    out.rejected[why] = s.u64("rejected count");
  }
  for (std::size_t i = 0, n = s.count("chunks_from", 12, std::size_t(1) << 32); i < n; ++i) {
    const std::uint32_t actor = s.u32("chunks_from actor");
    out.chunks_from[actor] = s.u64("chunks_from count");
  }
  const std::size_t tables = s.count("tables", 8, 1024);
  if (tables != tables_.size()) {
    s.fail("tables", std::to_string(tables) + " tables where this replay has " + std::to_string(tables_.size()));
  }
  for (std::size_t i = 0; i < tables; ++i) {
    if (s.string("table name", 256) != tables_[i]->options().name) s.fail("table name", "not this replay's table " + tables_[i]->options().name);
  }
  s.expect_end("service");

  core::io::Reader sq = file.section("sequencer");
  out.sequencer.restore(sq);
  sq.expect_end("sequencer");
  core::io::Reader in = file.section("ingest");
  out.ingest = std::make_unique<ExperienceIngest>(options_.n_step, options_.gamma);
  out.ingest->load(in);
  in.expect_end("ingest");

  core::io::Reader p = file.section("pending");
  out.pending_table = p.u64("pending tables done");
  const std::size_t pending = p.count("pending", 24, kMaxCount);
  if ((pending == 0 && out.pending_table != 0) || out.pending_table >= std::max<std::size_t>(tables_.size(), 1)) {
    p.fail("pending tables done", std::to_string(out.pending_table) + " of " + std::to_string(tables_.size()) + " tables");
  }
  for (std::size_t i = 0; i < pending; ++i) out.pending.push_back(read_transition(p));
  p.expect_end("pending");

  core::io::Reader q = file.section("queue");
  const std::size_t queued = q.count("queue", 64, options_.queue ? options_.queue_capacity : 0);
  for (std::size_t i = 0; i < queued; ++i) {
    msg::Experience c = read_chunk(q);
    if (const std::string why = core::validate_chunk(core::dds::wire::view_of(c), options_.expect); !why.empty()) {
      q.fail("queue", "queued chunk " + std::to_string(i) + ": " + why);
    }
    out.queue.push_back(std::move(c));
  }
  q.expect_end("queue");

  for (const auto& configured : tables_) {
    const std::string name = "table." + configured->options().name;
    core::io::Reader t = file.section(name);
    std::unique_ptr<Table> table = Table::load(t);
    t.expect_end(name.c_str());
    if (!(table->options() == configured->options())) t.fail("table options", "not the configured table " + configured->options().name);
    out.tables.push_back(std::move(table));
  }
}

bool ReplayService::restore() {
  const Clock::time_point start = Clock::now();
  Restored r;
  std::vector<core::io::SnapshotStore::Skipped> skipped;
  const auto loaded = store_->load_newest(kKind, [&](const core::io::SnapshotFile& f) {
    r = Restored{};
    decode(f, r);
  }, &skipped);
  restore_skipped_ = skipped.size();
  for (const auto& s : skipped) {
    core::log::warn() << "snapshot " << s.file << " not used" << (s.section.empty() ? "" : ", section " + s.section)
                      << ": " << s.reason << (loaded ? "; falling back to an earlier one" : "");
  }
  if (!loaded) {
    if (!skipped.empty()) core::log::warn() << "no usable snapshot in " << store_->folder().string() << ": starting empty";
    return false;
  }
  chunks_ = r.chunks;
  steps_ = r.steps;
  requests_served_ = r.requests_served;
  missing_steps_ = r.missing_steps;
  rejected_ = std::move(r.rejected);
  chunks_from_ = std::move(r.chunks_from);
  sequencer_ = std::move(r.sequencer);
  ingest_ = std::move(*r.ingest);
  pending_table_ = r.pending_table;
  pending_ = std::move(r.pending);
  // Each chunk to its actor's learner, whatever `learners` the snapshot's replay had.
  arrivals_ = 0;
  for (Lane& lane : lanes_) lane.queue.clear();
  for (msg::Experience& c : r.queue) lanes_[lane_of_actor(c.index())].queue.push_back({arrivals_++, std::move(c)});
  tables_ = std::move(r.tables);
  // On disk: this snapshot and perhaps an older one, whose positions are not known here. No
  // durable positions until this incarnation has written a snapshot of its own (then this one's:
  // the older of the two kept), so that the actors drop nothing a future restart might lack:
  // killed before its first write, the next incarnation restores this same snapshot, and the
  // actors resend everything beyond it, also what this one took in (tests/fleet/
  // test_replay_recovery.py, test_replay_killed_twice).
  durable_.clear();
  newest_written_ = sequencer_.positions();
  restored_ = true;
  restored_steps_ = steps_;
  restored_chunks_ = chunks_;
  restored_items_ = items();
  restore_ms_ = ms_since(start);
  std::string sizes;
  for (const auto& t : tables_) sizes += ", table " + t->options().name + " " + std::to_string(t->size()) + " items";
  core::log::info() << "restored " << loaded->path.string() << " in " << restore_ms_ << " ms: " << chunks_ << " chunks, "
                    << steps_ << " env steps" << sizes << ", " << pending_.size() << " pending, " << queued()
                    << " queued chunks";
  return true;
}

std::string ReplayService::snapshot(bool wait) {
  collect_write(wait);
  if (write_.valid()) return "";  // one write at a time; the next one is due soon enough
  const Clock::time_point start = Clock::now();
  std::vector<std::uint8_t> bytes = encode();
  pause_ms_ = ms_since(start);
  pause_max_ms_ = std::max(pause_max_ms_, pause_ms_);
  last_snapshot_ = Clock::now();
  writing_positions_ = sequencer_.positions();
  writing_steps_ = steps_;
  writing_items_ = items();
  core::io::SnapshotStore* store = store_.get();
  write_ = std::async(std::launch::async, [store, bytes = std::move(bytes)] {
    const Clock::time_point from = Clock::now();
    Written w;
    w.bytes = bytes.size();
    try {
      store->write(bytes);
    } catch (const std::exception& e) {
      w.error = e.what();
    }
    w.ms = ms_since(from);
    return w;
  });
  if (!wait) return "";
  const std::uint64_t failures = snapshot_failures_;
  collect_write(true);
  return snapshot_failures_ == failures ? "" : "the replay snapshot could not be written (see its log)";
}

void ReplayService::collect_write(bool wait) {
  if (!write_.valid()) return;
  if (!wait && write_.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return;
  const Written w = write_.get();
  if (!w.error.empty()) {
    ++snapshot_failures_;
    core::log::error() << "replay snapshot not written: " << w.error;
    return;
  }
  ++snapshots_;
  write_ms_ = w.ms;
  snapshot_bytes_ = w.bytes;
  snapshot_steps_ = writing_steps_;
  snapshot_items_ = writing_items_;
  durable_ = std::move(newest_written_);
  newest_written_ = writing_positions_;
  progress_changed_ = true;  // actors may forget what both kept snapshots hold
}

std::uint64_t ReplayService::items() const {
  std::uint64_t n = queued();
  for (const auto& t : tables_) n = std::max<std::uint64_t>(n, t->size());
  return n;
}

void ReplayService::finish() {
  if (!store_) return;
  const Clock::time_point start = Clock::now();
  if (snapshot(true).empty()) {
    core::log::info() << "snapshot written on the way out in " << ms_since(start) << " ms (" << snapshot_bytes_ << " bytes)";
  }
}

}  // namespace ddsrl::replay
