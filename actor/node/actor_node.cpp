#include "actor/node/actor_node.hpp"

#include "core/dds/wire.hpp"
#include "core/log.hpp"
#include "core/replay_shards.hpp"
#include "envs/registry.hpp"

namespace ddsrl::actor {

using Clock = std::chrono::steady_clock;
namespace wire = core::dds::wire;

ActorNode::ActorNode(ActorNodeOptions options) : o_(std::move(options)) {
  if (!o_.model) throw std::invalid_argument("an actor needs a model");
  venv_ = envs::make_vector_env(o_.env_id, o_.envs, envs::EnvOptions::parse(o_.env_id, o_.env_options));
  // Every actor and every incarnation of it explores with its own stream.
  const std::uint64_t seed = o_.seed * 1000003ULL + o_.id.index * 7919ULL + o_.id.incarnation * 104729ULL;
  behaviour_ = make_behaviour(o_.acting, o_.place, *venv_, *o_.model, seed, o_.expert);
  participant_ = std::make_unique<core::dds::Participant>(o_.dds);
  loop_ = std::make_unique<core::dds::NodeLoop>(*participant_, o_.id, signal_);
  shard_ = core::shard_of(o_.id.index, o_.replay_shards);
  experience_ = participant_->writer<msg::Experience>(core::dds::profile::kExperienceWriter,
                                                      o_.replay_shards > 1 ? static_cast<int>(shard_) : core::dds::kUnsharded);
  parameters_ = participant_->reader<msg::Parameters>(core::dds::profile::kParametersReader, &signal_);
  progress_ = participant_->reader<msg::ReplayProgress>(core::dds::profile::kStatusReader, &signal_);
  core::dds::stamp(o_.id, spare_);
}

ActorNode::~ActorNode() = default;

int ActorNode::run() { return loop_->run(*this); }

void ActorNode::take_parameters() {
  msg::Parameters p;
  while (parameters_->take(p)) {
    // Only newer weights: ordered by (learner epoch, version), so a restarted learner's count
    // (a higher epoch) supersedes its earlier life's, and nothing older ever comes back.
    if (p.run() != o_.id.run || (have_weights_ && wire::order_of(p) <= order_)) continue;
    const std::string why = wire::unpack(p, *o_.model);
    if (!why.empty()) {
      ++refused_;
      core::log::warn() << "refused parameters version " << p.version() << ": " << why;
      continue;
    }
    if (!have_weights_) {
      core::log::info() << "parameters version " << p.version() << " after " << loop_->seconds() << " s";
    }
    behaviour_->on_new_parameters(wire::return_statistics_of(p));
    have_weights_ = true;
    version_ = p.version();
    order_ = wire::order_of(p);
    chunks_at_version_ = 0;
    waiting_ = false;
  }
}

void ActorNode::take_progress() {
  const auto mine = [this](const std::vector<core::ChunkHeader>& positions) {
    for (const core::ChunkHeader& h : positions) {
      if (h.actor == o_.id.index && h.incarnation == o_.id.incarnation) return static_cast<std::int64_t>(h.chunk_number);
    }
    return std::int64_t{-1};
  };
  msg::ReplayProgress p;
  while (progress_->take(p)) {
    if (p.run() != o_.id.run || p.role() != "replay" || p.index() != shard_) continue;  // another shard's
    const std::int64_t position = mine(wire::positions_of(p));
    if (replays_seen_.empty() || p.incarnation() != replay_) {
      // An earlier replay's late words change nothing; a new one (not the first) restarted.
      if (!replays_seen_.insert(p.incarnation()).second) continue;
      const bool restarted = replays_seen_.size() > 1;
      replay_ = p.incarnation();
      // Whatever an earlier replay said was durable, this one has not said yet: its snapshot
      // folder may hold less (it restored the older snapshot, or the one it restored is all
      // there is), so nothing more is dropped until it says what it holds (trim()).
      durable_ = -1;
      if (restarted) {
        ++replay_restarts_;  // every new incarnation, also one that comes while we resend to another
        resend_from(position, true);
      }
    }
    replay_snapshots_ = p.snapshots();
    durable_ = std::max(durable_, mine(wire::durable_of(p)));
    if (position > taken_) {
      taken_ = position;
      taken_moved_ = Clock::now();
      waiting_ = false;
    }
  }
  if (resync_until_ >= 0) {
    if (taken_ >= resync_until_) {
      resync_until_ = -1;
    } else if (next_send_ == chunk_number_ && Clock::now() - taken_moved_ > std::chrono::duration<double>(3 * o_.pacing_timeout)) {
      resend_from(taken_, false);  // the resend (or what ran ahead of it) was lost: again
    }
  }
}

void ActorNode::resend_from(std::int64_t from, bool new_replay) {
  // A new replay (also one that replaced another before our resend to it was done) has to take
  // in everything we sent so far before the retries stop.
  if (new_replay) resync_until_ = static_cast<std::int64_t>(chunk_number_) - 1;
  const std::int64_t earlier = taken_;  // what an earlier replay had taken in
  taken_ = from;
  taken_moved_ = Clock::now();
  waiting_ = false;
  const std::uint64_t start = std::max<std::uint64_t>(kept_first_, static_cast<std::uint64_t>(from + 1));
  if (static_cast<std::uint64_t>(from + 1) < kept_first_) {
    core::log::warn() << "the replay holds our chunks up to " << from << " but we kept them from " << kept_first_
                      << " on: " << kept_first_ - static_cast<std::uint64_t>(from + 1) << " chunks cannot be sent again";
  }
  if (start >= next_send_) return;  // nothing sent that it lacks
  for (std::uint64_t n = start; n < next_send_; ++n) {
    msg::Experience& m = kept_[n - kept_first_];
    m.resend(std::max<std::uint8_t>(m.resend(), static_cast<std::int64_t>(n) <= earlier ? 2 : 1));
  }
  chunks_sent_again_ += next_send_ - start;
  if (new_replay) {
    core::log::info() << "replay incarnation " << replay_ << " holds our chunks up to " << from << ": sending chunks "
                      << start << " to " << next_send_ - 1 << " again";
  }
  next_send_ = start;
}

void ActorNode::trim() {
  // The invariant: a chunk is dropped only once a snapshot on disk that every future restart of
  // the replay could restore holds it, whatever the replay's incarnation: ReplayProgress.durable,
  // the positions of the older of the two snapshots the replay keeps (a corrupt newest one falls
  // back to it), of this incarnation's own writes (a restarted replay publishes none before it
  // has written one; replay_snapshot.cpp). Without snapshots, what the replay took in is all
  // there is. Beyond resend_chunks the oldest go anyway, counted (resend.overflow).
  const std::int64_t keep_after = replay_snapshots_ ? durable_ : taken_;
  while (!kept_.empty() && kept_first_ < next_send_) {
    const bool needed = static_cast<std::int64_t>(kept_first_) > keep_after;
    if (needed && kept_.size() <= o_.resend_chunks) break;
    overflow_ += needed;
    spare_ = std::move(kept_.front());
    kept_.pop_front();
    ++kept_first_;
  }
}

bool ActorNode::may_collect() {
  // Experience written before the replay's reader matched would reach nobody (volatile).
  if (!have_weights_) return false;
  if (experience_->matched() == 0) {
    // Weights came, so the fleet runs: a replay that never matches is the thing to report.
    if (loop_->seconds() >= next_match_report_) {
      if (next_match_report_ > 0) {
        core::log::warn() << "no replay yet after " << static_cast<int>(loop_->seconds())
                          << " s: the experience writer matched no reader";
      }
      next_match_report_ = loop_->seconds() + 10.0;
    }
    return false;
  }
  const auto now = Clock::now();
  const auto timeout = std::chrono::milliseconds(static_cast<long>(o_.pacing_timeout * 1000));
  const auto wait = [&](std::uint64_t& count) {  // true once the wait has lasted pacing_timeout
    if (!waiting_) {
      waiting_ = true;
      waiting_since_ = now;
      ++count;
    }
    return now - waiting_since_ >= timeout;
  };
  std::uint64_t version_waits = 0;
  const auto in_flight = static_cast<std::int64_t>(chunk_number_) - 1 - taken_;
  if (o_.pacing_window > 0 && in_flight >= o_.pacing_window) {
    if (!wait(paced_)) return false;
    ++probes_;  // nothing taken for a while: what was in flight is lost
    waiting_ = false;
    return true;
  }
  // Off-policy data may come from any version; on-policy data at most max_policy_lag behind.
  if (o_.experience == core::ExperienceKind::kTransitions ||
      chunks_at_version_ <= static_cast<std::uint64_t>(o_.max_policy_lag)) {
    return true;
  }
  // Waiting for a version. If our last chunk never reached the replay, that version may never
  // come: after pacing_timeout, collect another on this one.
  if (taken_ < static_cast<std::int64_t>(chunk_number_) - 1 && wait(version_waits)) {
    ++resent_;
    waiting_ = false;
    chunks_at_version_ = static_cast<std::uint64_t>(o_.max_policy_lag);
    return true;
  }
  // Taken in, and still no version long after: another on this version (the same weights, so
  // still on-policy) in place of the one its learner lost.
  if (o_.recollect_after > 0 && taken_ == static_cast<std::int64_t>(chunk_number_) - 1 &&
      now - taken_moved_ >= std::chrono::duration<double>(o_.recollect_after)) {
    ++recollected_;
    chunks_at_version_ = static_cast<std::uint64_t>(o_.max_policy_lag);
    return true;
  }
  return false;
}

bool ActorNode::step() {
  take_parameters();
  take_progress();
  trim();
  if (next_send_ == chunk_number_) {  // everything sent (and sent again): collect the next one
    if (!may_collect()) return false;
    behaviour_->collect(chunk_);
    chunk_.header = {o_.id.index, o_.id.incarnation, chunk_number_++, version_};
    msg::Experience m = std::move(spare_);
    core::dds::stamp(o_.id, m);
    wire::to_message(chunk_, m);
    kept_.push_back(std::move(m));
  }
  // Lossless profiles block while the replay is behind: the write gives up after 200 ms and
  // the next step retries, so Control and heartbeats are served meanwhile.
  if (experience_->write(kept_[next_send_ - kept_first_], Clock::now() + std::chrono::milliseconds(200))) {
    if (kept_[next_send_ - kept_first_].resend() == 0) ++chunks_at_version_;
    ++next_send_;
  }
  return true;
}

void ActorNode::fill_status(msg::Status& s) {
  s.env_steps(static_cast<std::uint64_t>(behaviour_->env_steps()));
  s.episodes(static_cast<std::uint64_t>(behaviour_->episodes()));
  s.policy_version(version_);
  // The returns of episodes finished since the last heartbeat (the deque keeps 100).
  const std::deque<double>& recent = behaviour_->recent_returns();
  const auto episodes = static_cast<std::uint64_t>(behaviour_->episodes());
  const std::uint64_t fresh = std::min<std::uint64_t>(episodes - reported_episodes_, recent.size());
  s.returns(std::vector<double>(recent.end() - static_cast<long>(fresh), recent.end()));
  reported_episodes_ = episodes;
  core::Metrics c = {{"chunks", static_cast<double>(chunk_number_)},
                     {"refused_parameters", static_cast<double>(refused_)},
                     {"refused_learners", static_cast<double>(refused_identities_)},
                     {"chunks_taken_by_replay", static_cast<double>(taken_ + 1)},
                     {"pacing_waits", static_cast<double>(paced_)},
                     {"pacing_probes", static_cast<double>(probes_)},
                     {"chunks_resent", static_cast<double>(resent_)},
                     {"chunks_recollected", static_cast<double>(recollected_)},
                     {"resend.replay_restarts", static_cast<double>(replay_restarts_)},
                     {"resend.chunks", static_cast<double>(chunks_sent_again_)},
                     {"resend.kept", static_cast<double>(kept_.size())},
                     {"resend.overflow", static_cast<double>(overflow_)}};
  for (const core::Metric& m : behaviour_->metrics()) c.push_back(m);  // its exploration rate
  wire::set_counters(c, s);
}

void ActorNode::finish() {
  core::log::info() << "stopped after " << chunk_number_ << " chunks, " << behaviour_->env_steps()
                    << " env steps, policy version " << version_;
}

}  // namespace ddsrl::actor
