#include "learner/node/learner_node.hpp"

#include <algorithm>
#include <cmath>
#include <csignal>
#include <filesystem>

#include "core/chunk_validator.hpp"
#include "core/dds/wire.hpp"
#include "core/log.hpp"
#include "core/paths.hpp"
#include "core/replay_shards.hpp"
#include "core/policy_file.hpp"
#include "learner/learner_snapshot.hpp"

namespace ddsrl::learner {

using Clock = std::chrono::steady_clock;
namespace wire = core::dds::wire;

LearnerNode::LearnerNode(LearnerNodeOptions options)
    : options_(std::move(options)), kind_(options_.algorithm->experience()), returns_(1) {
  // As ObsNormalizer starts (Stable-Baselines3's VecNormalize): the first data dominate at once.
  returns_.count = 1e-4;
  returns_.var.setOnes();
  const Algorithm& algorithm = *options_.algorithm;
  model_ = algorithm.make_model(options_.problem, options_.seed);
  if (kind_ == core::ExperienceKind::kRollouts) {
    rollout_learner_ = algorithm.make_rollout_learner(*model_, options_.problem, options_.seed);
    batch_ = 1;  // chunks one at a time
  } else {
    transition_learner_ = algorithm.make_transition_learner(*model_, options_.problem, options_.seed);
    batch_ = static_cast<std::uint32_t>(algorithm.replay().batch_size);
  }
  const core::PolicySpec& net = options_.problem.network;
  expect_ = {options_.id.run, net.obs_dim, net.discrete ? 1 : net.action_dim, net.discrete ? net.action_dim : 0, true};
  participant_ = std::make_unique<core::dds::Participant>(options_.dds);
  loop_ = std::make_unique<core::dds::NodeLoop>(*participant_, options_.id, signal_);
  parameters_ = participant_->writer<msg::Parameters>(core::dds::profile::kParametersWriter);
  if (options_.replay_shards < 1 || options_.replay_shards > core::kMaxReplayShards) {
    throw std::invalid_argument("replay_shards must be 1.." + std::to_string(core::kMaxReplayShards));
  }
  if (options_.learners < 1 || options_.learners > LearnerGroup::kMaxLearners) {
    throw std::invalid_argument("learners must be 1.." + std::to_string(LearnerGroup::kMaxLearners));
  }
  make_replay_endpoints();
  shard_sizes_.assign(requests_.size(), -1);
  answered_.assign(requests_.size(), false);
  progress_ = participant_->reader<msg::ReplayProgress>(core::dds::profile::kStatusReader, &signal_);
  bool restored = false;
  if (!options_.snapshot_dir.empty()) {
    // Each learner of a group its own files (index 0 keeps the name of a learner alone).
    const std::string name = options_.id.index == 0 ? "learner" : "learner" + std::to_string(options_.id.index);
    snapshots_ = std::make_unique<core::io::SnapshotStore>(options_.snapshot_dir, name);
    restored = restore();
  }
  epoch_ = std::max(epoch_, options_.min_epoch);
  published_ = std::max(published_, options_.min_version);
  // A fresh learner's first snapshot: a restart before the first period still runs as the
  // next epoch.
  if (snapshots_ && !restored) write_snapshot("at start");
  if (snapshots_ && options_.snapshot_seconds > 0) {
    next_snapshot_ = Clock::now() + std::chrono::milliseconds(static_cast<long>(options_.snapshot_seconds * 1000));
  }
  if (options_.learners > 1) {
    LearnerGroup::Options g;
    g.learners = options_.learners;
    g.peer_timeout = options_.group_peer_timeout;
    g.absent_timeout = options_.group_absent_timeout;
    g.admit = [this](const std::string& role, std::uint32_t index, std::uint32_t incarnation) {
      return loop_->gate().admit(role, index, incarnation);
    };
    g.while_waiting = [this] { loop_->heartbeat(*this); };
    g.stop_pending = [this] { return loop_->stop_pending(); };
    if (restored) g.listen = std::chrono::seconds(8);  // a restart: its group is likely running
    group_ = std::make_unique<LearnerGroup>(*participant_, options_.id, g);
    attach_group();
  }
}

void LearnerNode::commit(RestoredLearner& r) {
  // The learners refer to the model they were made with: they go first.
  rollout_learner_.reset();
  transition_learner_.reset();
  model_ = std::move(r.model);
  rollout_learner_ = std::move(r.rollout);
  transition_learner_ = std::move(r.transition);
  if (group_) attach_group();
}

void LearnerNode::attach_group() {
  const bool attached = rollout_learner_ ? rollout_learner_->set_gradient_sync(group_.get())
                                         : transition_learner_->set_gradient_sync(group_.get());
  if (!attached) throw std::invalid_argument("this algorithm's learner cannot train in a group of learners");
}

void LearnerNode::begin_group_update() {
  fingerprint_ = fingerprint();
  fingerprint_updates_ = updates_;
  updating_ = true;
  group_->begin_update(fingerprint_);
}

std::uint64_t LearnerNode::fingerprint() {
  model_->get_weights(weights_);
  return weights_fingerprint(weights_);
}

void LearnerNode::adopt_group_state(const std::vector<std::uint8_t>& bytes) {
  core::io::SnapshotFile file = core::io::SnapshotFile::parse(bytes, "the group's learner state", kLearnerSnapshotKind);
  RestoredLearner r = decode_learner_snapshot(file, *options_.algorithm, options_.problem, options_.seed);
  commit(r);
  // The group's counters, epoch included: its versions are this learner's from now on.
  const LearnerProgress& p = r.progress;
  epoch_ = p.epoch;
  version_ = p.version;
  published_ = p.version + 1;
  updates_ = p.updates;
  consumed_steps_ = p.consumed_steps;
  returns_ = p.returns;
  waiting_chunks_.clear();
}

bool LearnerNode::group_member() {
  if (!group_) return true;
  const bool was_member = group_->phase() == LearnerGroup::Phase::kMember;
  bool adopted = false;
  const LearnerGroup::Phase phase = group_->advance(
      [this] {
        const LearnerProgress p{epoch_, version_, updates_, consumed_steps_, returns_};
        return encode_learner_snapshot(p, *model_, rollout_learner_.get(), transition_learner_.get());
      },
      [&](const std::vector<std::uint8_t>& bytes) {
        adopt_group_state(bytes);
        adopted = true;
      });
  if (phase != LearnerGroup::Phase::kMember) return false;
  if (!was_member && !adopted) {
    publish();  // a group of its own: its first version, as a learner alone starts
  } else if (group_->coordinator() && !coordinating_) {
    // A takeover, or a joiner with the lowest index (the coordinator's restart): the version
    // the coordinator before it last published, from this learner now. Its writer is new and
    // holds nothing, so an actor that starts now would get no weights at all otherwise, and an
    // on-policy fleet would wait for the next version for good.
    core::log::info() << "coordinating the group of learners from version " << version_;
    publish(false);
  }
  coordinating_ = group_->coordinator();
  return true;
}

bool LearnerNode::restore() {
  const auto start = Clock::now();
  std::optional<RestoredLearner> r;
  std::vector<core::io::SnapshotStore::Skipped> skipped;
  const auto loaded = snapshots_->load_newest(kLearnerSnapshotKind, [&](const core::io::SnapshotFile& f) {
    r = decode_learner_snapshot(f, *options_.algorithm, options_.problem, options_.seed);
  }, &skipped);
  for (const auto& k : skipped) {
    core::log::warn() << "snapshot " << k.file << " not used" << (k.section.empty() ? "" : ": section '" + k.section + "'")
                      << ": " << k.reason;
  }
  if (!loaded) {
    if (!skipped.empty()) core::log::warn() << "no learner snapshot could be restored: starting afresh";
    return false;
  }
  commit(*r);
  const LearnerProgress& p = r->progress;
  epoch_ = p.epoch + 1;
  published_ = p.version + 1;
  version_ = p.version;
  updates_ = p.updates;
  consumed_steps_ = p.consumed_steps;
  returns_ = p.returns;
  core::log::info() << "restored " << loaded->path.string() << " (epoch " << p.epoch << ", version " << p.version
                    << ", " << p.updates << " updates) in "
                    << std::chrono::duration<double, std::milli>(Clock::now() - start).count() << " ms; running as epoch "
                    << epoch_;
  return true;
}

std::string LearnerNode::write_snapshot(const char* why) {
  if (!snapshots_) return "";
  const auto start = Clock::now();
  try {
    const LearnerProgress p{epoch_, version_, updates_, consumed_steps_, returns_};
    const std::vector<std::uint8_t> bytes =
        encode_learner_snapshot(p, *model_, rollout_learner_.get(), transition_learner_.get());
    const std::filesystem::path path = snapshots_->write(bytes);
    snapshot_ms_ = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
    ++snapshots_written_;
    core::log::debug() << "snapshot " << why << ": " << path.string() << " (" << bytes.size() << " bytes, " << snapshot_ms_
                       << " ms)";
    return "";
  } catch (const std::exception& e) {
    ++snapshot_failures_;
    core::log::error() << "snapshot " << why << " not written: " << e.what();
    return e.what();
  }
}

void LearnerNode::snapshot_when_due() {
  if (!snapshots_ || options_.snapshot_seconds <= 0 || Clock::now() < next_snapshot_) return;
  write_snapshot("periodic");
  next_snapshot_ = Clock::now() + std::chrono::milliseconds(static_cast<long>(options_.snapshot_seconds * 1000));
}

void LearnerNode::finish() {
  publish();
  // SIGTERM (the launcher's, or anyone's) means "snapshot and exit": `launch --resume` continues.
  const core::dds::StopCause& cause = loop_->stop_cause();
  if (cause.kind == core::dds::StopCause::kSignal && cause.signal == SIGTERM) write_snapshot("on SIGTERM");
}

LearnerNode::~LearnerNode() = default;

void LearnerNode::make_replay_endpoints() {
  const auto shards = static_cast<std::uint32_t>(options_.replay_shards);
  for (std::uint32_t r = 0; r < shards; ++r) {
    const int topic = shards > 1 ? static_cast<int>(r) : core::dds::kUnsharded;
    requests_.push_back(participant_->writer<msg::SampleRequest>(core::dds::profile::kRequestWriter, topic));
    priorities_.push_back(participant_->writer<msg::Priorities>(core::dds::profile::kRequestWriter, topic));
  }
  // A learner of several gets the replies to its own requests only.
  replies_ = participant_->reader<msg::SampleReply>(
      core::dds::profile::kReplyReader, &signal_,
      options_.learners > 1 ? core::dds::Subtopic::learner(static_cast<int>(options_.id.index)) : core::dds::Subtopic{});
}

void LearnerNode::reconnect_replay(const std::string& why) {
  core::log::warn() << why << ": making the request writer(s) and the reply reader anew (new matches and, with "
                    << "DDS Security, new keys); asking again once they match";
  ++reconnects_;
  abandon_outstanding();
  replies_.reset();
  requests_.clear();
  priorities_.clear();
  make_replay_endpoints();
  requested_ = false;  // step() waits for the matches and fills the pipeline, as at the start
  answered_.assign(requests_.size(), false);
  first_reply_wait_ = std::chrono::seconds(1);
  reconnect_after_ = std::min<Clock::duration>(2 * reconnect_after_, kReconnectAtMost);
  last_reply_at_ = Clock::now();
}

int LearnerNode::run() {
  // Version 0: actors start at once, and late joiners get it (transient-local). A group's
  // first version comes when it forms (group_member()).
  if (!group_) publish();
  return loop_->run(*this);
}

void LearnerNode::abandon_outstanding() {
  reissued_ += outstanding_.size();
  // Their replies may still come (a slow replay, a long poll of the queue): data all the same.
  for (const auto& [id, asked] : outstanding_) asked_again_.emplace(id, asked.shard);
  while (asked_again_.size() > kMaxAskedAgain) asked_again_.erase(asked_again_.begin());
  outstanding_.clear();
  // A batch gathering its parts still completes with late ones, but no longer stands for one
  // of the pipeline's: those are asked for anew.
  for (auto& [id, b] : batches_) b.live = false;
  while (batches_.size() > kMaxBatchesKept) retire_batch(batches_.begin()->first);
}

std::string LearnerNode::endpoint_matches() const {
  std::string matched;
  for (const auto& w : requests_) matched += (matched.empty() ? "" : ", ") + std::to_string(w->matched());
  return "the request writer(s) match " + matched + " reader(s), the reply reader " +
         std::to_string(replies_->matched()) + " writer(s)";
}

void LearnerNode::reissue(const char* why) {
  if (!outstanding_.empty()) {
    core::log::info() << "asking again for the " << outstanding_.size() << " outstanding requests: " << why;
  }
  abandon_outstanding();
  fill_pipeline();
  // On-policy actors collect one chunk per version and then wait for the next: if the chunks
  // the lost replies carried are gone, only a new version makes them collect again. (Not in
  // a group: its members count versions alike, and one reissuing must not count ahead.)
  if (kind_ == core::ExperienceKind::kRollouts && !group_) publish();
}

void LearnerNode::reask_shard(std::uint32_t shard, const char* why) {
  std::vector<std::uint64_t> ids;
  for (const auto& [id, asked] : outstanding_) {
    if (asked.shard == shard) ids.push_back(id);
  }
  if (!ids.empty()) core::log::info() << "asking replay shard " << shard << " again for " << ids.size() << " requests: " << why;
  reissued_ += ids.size();
  for (std::uint64_t id : ids) {
    // Its reply may still come: a batch takes whichever of the two answers comes first.
    outstanding_.erase(id);
    asked_again_.emplace(id, shard);
    if (kind_ == core::ExperienceKind::kRollouts) {
      send_request(shard, batch_);
      continue;
    }
    const auto part = part_of_.find(id);
    if (part == part_of_.end()) continue;
    const std::uint64_t batch_id = part->second.first;
    const Batch& b = batches_.at(batch_id);
    if (const std::optional<std::uint64_t> again = send_request(shard, b.portions[shard])) {
      part_of_[*again] = {batch_id, shard};
    } else {
      const bool live = b.live;
      retire_batch(batch_id);  // it cannot be completed
      if (live) request();
    }
  }
  while (asked_again_.size() > kMaxAskedAgain) asked_again_.erase(asked_again_.begin());
  issued_at_ = Clock::now();
}

void LearnerNode::retire_batch(std::uint64_t batch_id) {
  // Parts still on their way are answers no longer waited for: late, not unrequested.
  std::erase_if(part_of_, [&](const auto& p) {
    if (p.second.first != batch_id) return false;
    if (outstanding_.erase(p.first) == 1) asked_again_.emplace(p.first, p.second.second);
    return true;
  });
  batches_.erase(batch_id);
}

void LearnerNode::watch_replay() {
  // A replay that restarted (a new incarnation on its progress topic) knows none of the
  // requests its earlier life had: ask again (a shard: only its own parts, the other shards'
  // stay as they are). So does a request that was never answered.
  const bool sharded = answered_.size() > 1;
  msg::ReplayProgress p;
  while (progress_->take(p)) {
    if (p.run() != options_.id.run || p.role() != "replay" || p.index() >= answered_.size()) continue;
    auto [known, first] = replays_.try_emplace(p.index(), p.incarnation());
    if (!first && known->second != p.incarnation() && requested_) {
      known->second = p.incarnation();
      // Its progress can arrive before its request reader has matched ours, and what we ask
      // before that is lost: until the new replay's first reply, ask again soon, as at start
      // (it once waited the 30 s timeout here).
      answered_[p.index()] = false;
      first_reply_wait_ = std::chrono::seconds(1);
      if (sharded) {
        reask_shard(p.index(), "it restarted");
      } else {
        reissue("the replay restarted");
      }
    }
    known->second = p.incarnation();
    // What a shard holds splits the batches: from its progress too, so that a shard asked for
    // nothing (it held nothing) is asked again once it holds something.
    if (sharded && kind_ == core::ExperienceKind::kTransitions) {
      if (p.items() >= 0 && p.items() <= options_.shard_capacity) {
        shard_sizes_[p.index()] = p.items();
      } else {
        ++rejected_["progress_bad_items"];
      }
    }
  }
  const auto now = Clock::now();
  // Until the first reply of this life (of every shard), ask again soon (1 s, doubling): a
  // request or reply written between one side's match and the other's is lost (volatile
  // topics), most of all after a restart, while the replay still matches the dead learner's
  // reader.
  const bool all_answered = std::all_of(answered_.begin(), answered_.end(), [](bool a) { return a; });
  if (!all_answered && requested_ && now - issued_at_ > first_reply_wait_) {
    first_reply_wait_ = std::min<Clock::duration>(2 * first_reply_wait_, kRequestTimeout);
    if (!sharded) {
      reissue("no reply yet");
      return;
    }
    for (std::uint32_t r = 0; r < answered_.size(); ++r) {
      if (!answered_[r]) reask_shard(r, "no reply yet");
    }
  }
  // A batch that could not be asked for (a request not written) leaves the pipeline short:
  // fill it up again, at most once a second.
  if (kind_ == core::ExperienceKind::kTransitions && requested_ && now - refilled_at_ > std::chrono::seconds(1)) {
    const auto live = std::count_if(batches_.begin(), batches_.end(), [](const auto& b) { return b.second.live; });
    for (auto i = live; i < options_.inflight; ++i) request();
    refills_ += static_cast<std::uint64_t>(std::max<long>(0, options_.inflight - live));
    refilled_at_ = now;
  }
  if (kind_ == core::ExperienceKind::kRollouts && now - last_update_ > kRolloutStall) {
    last_update_ = now;
    reissue("no update for 10 s");
    return;
  }
  if (kind_ == core::ExperienceKind::kTransitions && !outstanding_.empty() && now - last_reply_at_ > reconnect_after_) {
    reconnect_replay("no reply of the replay for " +
                     std::to_string(std::chrono::duration_cast<std::chrono::seconds>(now - last_reply_at_).count()) +
                     " s while asking (" + endpoint_matches() + ")");
    return;
  }
  for (const auto& [id, asked] : outstanding_) {
    if (now - asked.sent > kRequestTimeout) {
      // With the endpoints' matches: a request writer matched to no reader (or a reply reader
      // to no writer) is where a lasting loss would be, and the log is what is left of it.
      core::log::warn() << "a request went unanswered for 30 s: " << endpoint_matches();
      reissue("a request went unanswered for 30 s");
      return;
    }
  }
}

bool LearnerNode::step() {
  try {
    return step_once();
  } catch (const LearnerGroup::Interrupted& e) {
    // The loop ends now (the stop is pending) and finish() publishes the round before's weights.
    core::log::info() << "update " << updates_ + 1 << " left unfinished: " << e.what();
    updating_ = false;
    return false;
  }
}

bool LearnerNode::step_once() {
  snapshot_when_due();
  if (!group_member()) return false;
  // Requests go out once the replay service listens and can answer: a request or reply
  // written before its reader matched would reach nobody (the topics are volatile).
  if (!requested_) {
    const bool every_shard = std::all_of(requests_.begin(), requests_.end(), [](const auto& w) { return w->matched() > 0; });
    if (!every_shard || replies_->matched() < static_cast<int>(requests_.size())) {
      // Which half is missing is the first thing to know when a fleet never starts.
      if (loop_->seconds() >= next_match_report_) {
        next_match_report_ = loop_->seconds() + 10.0;
        if (loop_->seconds() >= 10.0) {
          std::string matched;
          for (const auto& w : requests_) matched += (matched.empty() ? "" : ", ") + std::to_string(w->matched());
          core::log::warn() << "no replay yet after " << static_cast<int>(loop_->seconds())
                            << " s: the request writer(s) matched " << matched << " reader(s), the reply reader "
                            << replies_->matched() << " writer(s) of " << requests_.size();
        }
      }
      return false;
    }
    fill_pipeline();
    requested_ = true;
    last_reply_at_ = Clock::now();
    core::log::debug() << "the replay matched after " << loop_->seconds() << " s: " << options_.inflight << " requests out";
    requested_at_ = Clock::now();
    last_update_ = requested_at_;
    waited_before_requests_ = loop_->seconds_waited();
  }
  watch_replay();
  msg::SampleReply reply;
  if (!replies_->take(reply)) return false;
  if (reply.learner_index() != options_.id.index || reply.learner_incarnation() != options_.id.incarnation) return true;
  if (reply.run() != options_.id.run || reply.role() != "replay" || reply.index() >= answered_.size() ||
      !loop_->gate().admit(reply.role(), reply.index(), reply.incarnation())) {
    ++rejected_["not_the_runs_replay"];
    return true;
  }
  // Only what this learner asked for and is still waiting for, or asked for again: a late
  // reply is taken, without a request in its place (the requests asked again replaced it).
  // And only from the shard it was asked of: another shard's answer is not this part of the
  // batch, and the request stays open for the right one.
  const auto outstanding = outstanding_.find(reply.request_id());
  const auto again = asked_again_.find(reply.request_id());
  const std::optional<std::uint32_t> asked_of = outstanding != outstanding_.end() ? std::optional(outstanding->second.shard)
                                                : again != asked_again_.end()     ? std::optional(again->second)
                                                                                  : std::nullopt;
  if (!asked_of) {
    ++rejected_["unrequested_reply"];
    return true;
  }
  if (*asked_of != reply.index()) {
    ++rejected_["reply_wrong_shard"];
    return true;
  }
  last_reply_at_ = Clock::now();
  reconnect_after_ = kReconnectAfter;
  const bool on_time = outstanding != outstanding_.end();
  if (on_time) {
    outstanding_.erase(outstanding);
  } else {
    asked_again_.erase(again);
    ++late_replies_;
  }
  if (!answered_[reply.index()]) {
    core::log::info() << "first reply of " << (answered_.size() > 1 ? "replay shard " + std::to_string(reply.index()) : "this replay")
                      << " after " << loop_->seconds() << " s";
  }
  answered_[reply.index()] = true;
  if (kind_ == core::ExperienceKind::kRollouts) {
    // Ask for the next chunk before training on this one: the pipeline stays full.
    if (on_time) request(reply.index());
    rollout_reply(reply);
  } else {
    transition_part(reply);
  }
  return true;
}

std::optional<std::uint64_t> LearnerNode::send_request(std::uint32_t shard, std::uint32_t size) {
  msg::SampleRequest r;
  core::dds::stamp(options_.id, r);
  r.request_id(next_request_++);
  r.table(kind_ == core::ExperienceKind::kRollouts ? "queue" : options_.table);
  r.batch_size(size);
  if (!requests_[shard]->write(r, Clock::now() + std::chrono::seconds(5))) return std::nullopt;
  outstanding_[r.request_id()] = {Clock::now(), shard};
  return r.request_id();
}

void LearnerNode::request(std::uint32_t shard) {
  if (kind_ == core::ExperienceKind::kRollouts) {
    send_request(shard, batch_);
    return;
  }
  const std::uint64_t id = next_batch_++;
  Batch b;
  b.portions = requests_.size() == 1 ? std::vector<std::uint32_t>{batch_} : core::shard_portions(batch_, shard_sizes_);
  b.parts.resize(requests_.size());
  b.have.assign(requests_.size(), false);
  std::vector<std::uint64_t> sent;
  for (std::uint32_t r = 0; r < b.portions.size(); ++r) {
    if (b.portions[r] == 0) continue;
    const std::optional<std::uint64_t> rid = send_request(r, b.portions[r]);
    if (!rid) {
      // A batch missing a part can never be trained on: none of it stays asked for (the
      // pipeline is one short until watch_replay() refills it).
      for (std::uint64_t s : sent) outstanding_.erase(s);
      return;
    }
    sent.push_back(*rid);
    ++b.missing;
  }
  for (std::size_t i = 0, r = 0; r < b.portions.size(); ++r) {
    if (b.portions[r] > 0) part_of_[sent[i++]] = {id, static_cast<std::uint32_t>(r)};
  }
  batches_.emplace(id, std::move(b));
}

void LearnerNode::fill_pipeline() {
  const std::uint32_t shards = kind_ == core::ExperienceKind::kRollouts ? static_cast<std::uint32_t>(requests_.size()) : 1;
  for (std::uint32_t r = 0; r < shards; ++r) {
    for (int i = 0; i < options_.inflight; ++i) request(r);
  }
  issued_at_ = Clock::now();
}

void LearnerNode::rollout_reply(msg::SampleReply& reply) {
  if (reply.chunks().size() > batch_) {
    ++rejected_["wrong_batch"];
    return;
  }
  for (msg::Experience& c : reply.chunks()) {
    // What a reply carries is checked as the replay checked it: it may not come from the replay.
    const core::ChunkView view = wire::view_of(c);
    if (const std::string why = core::validate_chunk(view, expect_); !why.empty()) {
      ++rejected_["chunk_" + why];
      continue;
    }
    // The run's statistics see every chunk the replay accepted, used or not.
    try {
      if (core::ObsNormalizer* n = model_->obs_normalizer()) n->merge(core::obs_moments_of(view));
      returns_.merge(core::return_moments_of(view));
    } catch (const std::invalid_argument&) {
      ++rejected_["bad_moments"];
      continue;
    }
    waiting_chunks_.push_back(std::move(c));
  }
  // Off by more than the allowed lag (on arrival, or after waiting here while an update
  // ran): the data of a policy too old to correct for.
  std::erase_if(waiting_chunks_, [&](const msg::Experience& c) {
    const bool stale = c.policy_version() + static_cast<std::uint64_t>(options_.max_policy_lag) < version_;
    stale_chunks_ += stale;
    return stale;
  });
  const auto need = static_cast<std::size_t>(options_.chunks_per_update);
  if (waiting_chunks_.size() < need) return;
  std::vector<const msg::Experience*> use;
  std::uint64_t oldest = version_;
  for (std::size_t i = 0; i < need; ++i) {
    use.push_back(&waiting_chunks_[i]);
    oldest = std::min(oldest, use.back()->policy_version());
  }
  policy_lag_ = version_ - oldest;
  wire::to_rollout(use, options_.problem.network.discrete, rollout_);
  const float progress = std::max(
      0.0f, 1.0f - static_cast<float>(consumed_steps_) / static_cast<float>(options_.problem.total_env_steps));
  if (group_) begin_group_update();
  rollout_learner_->learn(rollout_, progress, metrics_);
  // Counted once the update is made (a stop may interrupt a group's: LearnerGroup::Interrupted).
  // A group's update is every learner's rollout together: the schedules run as for one
  // learner on all of them (and alike in every member).
  consumed_steps_ += static_cast<std::uint64_t>(rollout_.size()) * static_cast<std::uint64_t>(options_.learners);
  waiting_chunks_.erase(waiting_chunks_.begin(), waiting_chunks_.begin() + static_cast<long>(need));
  updated();
}

void LearnerNode::transition_part(const msg::SampleReply& reply) {
  const auto part = part_of_.find(reply.request_id());
  if (part == part_of_.end()) {  // a part of a batch done or given up, asked for again: late
    ++late_parts_dropped_;
    return;
  }
  const auto [batch_id, shard] = part->second;
  Batch& b = batches_.at(batch_id);
  if (b.have[shard]) {  // the other answer of a part asked for twice came first
    ++late_parts_dropped_;
    return;
  }
  const core::ModelLayout layout = model_->layout();
  const int action_dim = layout.discrete ? 1 : layout.action_dim;
  core::TransitionBatch& data = b.parts[shard];
  std::string why = wire::from_reply(reply, layout.obs_dim, action_dim, data);
  if (why.empty() && data.size() != static_cast<int>(b.portions[shard])) why = "wrong_batch";
  if (why.empty() && reply.table_size() > options_.shard_capacity) why = "bad_table_size";  // more than it can hold
  if (why.empty()) why = batch_problem(layout, data);
  if (!why.empty()) {
    ++rejected_["reply_" + why];
    // The batch cannot be completed; the next is asked for in its place (the pipeline stays
    // full), and its other parts are dropped when they come.
    const bool live = b.live;
    retire_batch(batch_id);
    if (live) request();
    return;
  }
  shard_sizes_[shard] = reply.table_size();
  b.have[shard] = true;
  if (--b.missing > 0) return;
  // The next batch is asked for when this one is done (trained on, or given up), so that the
  // pipeline stays full whatever the shards' speeds; a batch replaced by a reissue is not the
  // pipeline's.
  if (b.live) request();
  learn_transitions(batch_id);
}

void LearnerNode::learn_transitions(std::uint64_t batch_id) {
  Batch& b = batches_.at(batch_id);
  std::vector<core::ShardPart> parts;
  if (b.parts.size() == 1) {
    std::swap(batch_data_, b.parts[0]);
  } else {
    for (std::size_t r = 0; r < b.parts.size(); ++r) parts.push_back({&b.parts[r], b.portions[r]});
    // Each part was checked against its portion and the network as it came: a failure here
    // is a defect, not a peer's doing.
    if (const std::string why = core::merge_shard_batches(parts, batch_data_); !why.empty()) {
      throw std::logic_error("replay shards' parts do not merge: " + why);
    }
  }
  const core::ReplaySpec replay = options_.algorithm->replay();
  // A group's batch is every learner's part together (replay.batch_size is one part).
  const double expected_updates =
      std::max(1.0, static_cast<double>(options_.problem.total_env_steps) * replay.samples_per_insert /
                        (static_cast<double>(replay.batch_size) * options_.learners));
  const float progress = static_cast<float>(std::min(1.0, static_cast<double>(updates_) / expected_updates));
  if (group_) begin_group_update();
  transition_learner_->learn(batch_data_, progress, new_priorities_, metrics_);
  if (replay.prioritized()) {
    // Each shard gets the priorities of its own keys (the parts lie side by side, in shard order).
    std::size_t at = 0;
    for (std::size_t r = 0; r < b.portions.size(); ++r) {
      const std::size_t n = b.portions[r];
      if (n == 0) continue;
      msg::Priorities p;
      core::dds::stamp(options_.id, p);
      p.table(options_.table);
      p.keys(std::vector<core::Key>(batch_data_.keys.begin() + static_cast<long>(at),
                                             batch_data_.keys.begin() + static_cast<long>(at + n)));
      p.values(std::vector<double>(new_priorities_.begin() + static_cast<long>(at),
                                   new_priorities_.begin() + static_cast<long>(at + n)));
      priorities_[r]->write(p, Clock::now() + std::chrono::seconds(5));
      at += n;
    }
  }
  retire_batch(batch_id);
  updated();
}

std::string LearnerNode::batch_problem(const core::ModelLayout& layout, const core::TransitionBatch& batch) const {
  // The network's own limits: an action index it has a Q value for, a discount in [0, 1].
  if (layout.discrete) {
    for (Eigen::Index j = 0; j < batch.action.cols(); ++j) {
      const float a = batch.action(0, j);
      if (!(a >= 0 && a < static_cast<float>(layout.action_dim)) || a != std::floor(a)) return "bad_action";
    }
  }
  if (!((batch.discount.array() >= 0).all() && (batch.discount.array() <= 1).all())) return "bad_discount";
  return "";
}

void LearnerNode::updated() {
  updating_ = false;
  ++updates_;
  last_update_ = Clock::now();
  if (updates_ % static_cast<std::uint64_t>(options_.publish_every) == 0) publish();
}

void LearnerNode::publish(bool next) {
  if (next) version_ = published_++;
  if (group_ && !group_->coordinator()) return;
  msg::Parameters p;
  core::dds::stamp(options_.id, p);
  p.version(version_);
  p.epoch(epoch_);
  p.updates(updates_);
  wire::pack(*model_, p);
  wire::set_return_statistics(returns_, p);
  if (!parameters_->write(p, Clock::now() + std::chrono::seconds(5))) {
    core::log::warn() << "parameters version " << p.version() << " could not be published";
  }
}

std::string LearnerNode::checkpoint(const std::string& path) {
  std::string why;
  const std::filesystem::path base = std::filesystem::path(options_.run_folder) / "checkpoints";
  const std::filesystem::path file = core::confined_path(base, path, why);
  if (file.empty()) return why;
  if (std::string why = core::make_confined_folders(base, file); !why.empty()) return why;
  try {
    core::write_policy_file(file.string(), options_.checkpoint_metadata, *model_);
  } catch (const std::exception& e) {
    return e.what();
  }
  // And the whole learner, for a restart (the policy file is the model only).
  return write_snapshot("on a checkpoint command");
}

double LearnerNode::idle_fraction() const {
  if (!requested_) return 1.0;
  const double busy_and_idle = std::chrono::duration<double>(Clock::now() - requested_at_).count();
  return busy_and_idle > 0 ? (loop_->seconds_waited() - waited_before_requests_) / busy_and_idle : 1.0;
}

void LearnerNode::fill_status(msg::Status& s) {
  s.policy_version(version_);
  core::Metrics c = {{"updates", static_cast<double>(updates_)},
                     {"version", static_cast<double>(version_)},
                     {"consumed_steps", static_cast<double>(consumed_steps_)},
                     {"stale_chunks_dropped", static_cast<double>(stale_chunks_)},
                     {"policy_lag", static_cast<double>(policy_lag_)},
                     {"requests_outstanding", static_cast<double>(outstanding_.size())},
                     {"requests_reissued", static_cast<double>(reissued_)},
                     {"replies_matched", static_cast<double>(replies_->matched())},
                     {"replay_reconnects", static_cast<double>(reconnects_)},
                     {"late_replies", static_cast<double>(late_replies_)},
                     {"late_parts_dropped", static_cast<double>(late_parts_dropped_)},
                     {"pipeline_refills", static_cast<double>(refills_)},
                     {"idle_fraction", idle_fraction()},
                     {"epoch", static_cast<double>(epoch_)},
                     {"snapshots", static_cast<double>(snapshots_written_)},
                     {"snapshot_failures", static_cast<double>(snapshot_failures_)},
                     {"snapshot_ms", snapshot_ms_}};
  for (std::size_t r = 0; r < requests_.size(); ++r) {
    c.push_back({"requests_matched." + std::to_string(r), static_cast<double>(requests_[r]->matched())});
  }
  if (shard_sizes_.size() > 1) {
    for (std::size_t r = 0; r < shard_sizes_.size(); ++r) {
      c.push_back({"shard_size." + std::to_string(r), static_cast<double>(std::max<std::int64_t>(0, shard_sizes_[r]))});
    }
  }
  if (group_) {
    group_->counters(c);
    // 48 bits: exact in a Status counter (a double); equal in every member of the group. A
    // Status can go out from inside an update (a round's wait), when the weights are
    // half-changed: then it is of the weights at the update's start.
    if (!updating_) {
      fingerprint_ = fingerprint();
      fingerprint_updates_ = updates_;
    }
    c.push_back({"weights_fingerprint", static_cast<double>(fingerprint_ & ((std::uint64_t{1} << 48) - 1))});
    c.push_back({"weights_fingerprint_updates", static_cast<double>(fingerprint_updates_)});  // the updates it is after
  }
  for (const auto& [why, n] : rejected_) c.push_back({"rejected_" + why, static_cast<double>(n)});
  c.insert(c.end(), metrics_.begin(), metrics_.end());
  wire::set_counters(c, s);
}

}  // namespace ddsrl::learner
