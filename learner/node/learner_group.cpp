#include "learner/node/learner_group.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "core/log.hpp"
#include "learner/node/group_round.hpp"

namespace ddsrl::learner {
namespace {

constexpr std::uint8_t kHello = 3;  // Gradient.op: no values (idl/ddsrl.idl)

std::uint32_t bit(std::uint32_t index) { return std::uint32_t{1} << index; }

double seconds(LearnerGroup::Clock::duration d) { return std::chrono::duration<double>(d).count(); }

}  // namespace

std::uint64_t weights_fingerprint(std::span<const float> weights) {
  // FNV-1a over 32-bit words (a weight at a time), then a final mix.
  std::uint64_t h = 14695981039346656037ull;
  for (const float w : weights) {
    std::uint32_t u;
    std::memcpy(&u, &w, sizeof u);
    h = (h ^ u) * 1099511628211ull;
  }
  h ^= h >> 33;
  h *= 0xff51afd7ed558ccdull;
  return h ^ (h >> 33);
}

LearnerGroup::LearnerGroup(core::dds::Participant& participant, core::dds::NodeId self, Options options)
    : participant_(participant), self_(std::move(self)), options_(options) {
  if (options_.learners < 2 || options_.learners > kMaxLearners) {
    throw std::invalid_argument("a learner group has 2.." + std::to_string(kMaxLearners) + " learners, not " +
                                std::to_string(options_.learners));
  }
  if (self_.index >= static_cast<std::uint32_t>(options_.learners)) {
    throw std::invalid_argument("learner index " + std::to_string(self_.index) + " is not below fleet.learners " +
                                std::to_string(options_.learners));
  }
  gradients_ = participant_.writer<msg::Gradient>(core::dds::profile::kGroupWriter);
  gradient_reader_ = participant_.reader<msg::Gradient>(core::dds::profile::kGroupReader, &signal_);
  states_ = participant_.writer<msg::LearnerState>(core::dds::profile::kGroupWriter);
  state_reader_ = participant_.reader<msg::LearnerState>(core::dds::profile::kGroupReader, &signal_);
}

LearnerGroup::~LearnerGroup() = default;

std::uint32_t LearnerGroup::coordinator_index() const { return view_.empty() ? self_.index : view_.begin()->first; }

bool LearnerGroup::coordinator() const { return phase_ == Phase::kMember && coordinator_index() == self_.index; }

std::uint32_t LearnerGroup::mask() const {
  std::uint32_t m = 0;
  for (const auto& [index, incarnation] : view_) m |= bit(index);
  return m;
}

void LearnerGroup::send(std::uint8_t op, std::span<const double> values) {
  msg::Gradient g;
  core::dds::stamp(self_, g);
  g.round(round_);
  g.members(phase_ == Phase::kMember ? mask() : 0);
  g.op(op);
  g.weights_hash(fingerprint_);
  // Exactly a float each (a gradient's are): half the bytes, nothing lost.
  const bool single = std::all_of(values.begin(), values.end(),
                                  [](double v) { return static_cast<double>(static_cast<float>(v)) == v || std::isnan(v); });
  if (single) {
    g.floats().assign(values.begin(), values.end());
  } else {
    g.values().assign(values.begin(), values.end());
  }
  // KEEP_LAST: never blocks on a dead peer's reader (deploy/qos, ddsrl.group.writer).
  gradients_->write(g, Clock::now() + std::chrono::seconds(1));
  if (op != kHello) {
    sent_.push_back(std::move(g));
    if (sent_.size() > kSentKept) sent_.pop_front();
  }
}

bool LearnerGroup::take() {
  bool heard_group = false;
  const auto learners = static_cast<std::uint32_t>(options_.learners);
  gradient_reader_->take_each(64, [&](msg::Gradient& g, std::chrono::system_clock::time_point) {
    if (g.index() == self_.index && g.incarnation() == self_.incarnation && g.run() == self_.run) return;  // our own
    if (g.run() != self_.run || g.role() != "learner" || g.index() >= learners || g.index() == self_.index ||
        g.op() > kHello) {
      ++ignored_;
      return;
    }
    if (options_.admit && !options_.admit(g.role(), g.index(), g.incarnation())) {
      ++refused_;  // another process claims a learner the launcher started
      return;
    }
    // Alive as our member: any message of a member's life whose list has another of our
    // members (us, or one we know and it does not yet know us: we joined since it last heard
    // its coordinator), a heartbeat as much as a part (a member waiting for its data sends
    // heartbeats, advance(), and is not timed out, combine()). Not a joiner's hello (members
    // 0: served, it has not taken its state yet, and is timed out and served again), nor a
    // member that has dropped us and goes on alone (timed out, it is a stranger whose group
    // the rival rule below settles).
    if (const auto member = view_.find(g.index());
        member != view_.end() && (member->second == 0 || member->second == g.incarnation()) &&
        (g.members() & mask() & ~bit(g.index())) != 0) {
      heard_at_[g.index()] = Clock::now();
    }
    if (g.members() != 0 && phase_ == Phase::kMember) {
      // Another life of one of our members coordinating a group without us (it restarted and
      // heard none): two groups, two publishers. The one around the lower index goes on; a
      // member of the other leaves, and its restart joins the first.
      // Likewise a learner this one dropped (or never knew) that goes on in a group of its own
      // (each timed the other out): two groups again.
      const auto member = view_.find(g.index());
      const bool other_life = member != view_.end() && member->second != 0 && member->second != g.incarnation();
      const bool stranger = member == view_.end();
      // The group further on wins (more rounds: the state the actors' newest weights come
      // from), at equal rounds the one around the lower index.
      const bool ahead = g.round() > round_ || (g.round() == round_ && g.index() < coordinator_index());
      if ((other_life || stranger) && !(g.members() & bit(self_.index)) && ahead) {
        throw Expelled("learner " + std::to_string(g.index()) + " (incarnation " + std::to_string(g.incarnation()) +
                       ") is in a group without this learner that is further on (round " + std::to_string(g.round()) +
                       ", this one " + std::to_string(round_) + "); this one leaves its group to join that one");
      }
    }
    if (g.members() != 0) {
      heard_group = true;
      if (phase_ != Phase::kMember) {
        heard_from_.insert(g.index());
        if (g.index() <= listed_by_) {  // the lowest sender's list is the coordinator's
          listed_by_ = g.index();
          listed_ = g.members();
        }
      }
    }
    if (g.op() == kHello) {
      if (g.members() != 0 || phase_ != Phase::kMember) return;  // a member's heartbeat
      // A learner asking to join; one of our members by that index has restarted (its old
      // life is gone), unless it is the life we already took in.
      const auto member = view_.find(g.index());
      if (member != view_.end()) {
        // Served: its hellos still coming for a moment is usual; for longer, our state never
        // reached it (its reader matched after we wrote): it is served again.
        const auto served = served_at_.find(g.index());
        if (member->second == g.incarnation() && served != served_at_.end() && Clock::now() - served->second < kServeAgain) return;
        if (member->second != g.incarnation()) {
          drop(g.index(), "it restarted (incarnation " + std::to_string(g.incarnation()) + ")");
        }
      }
      joiners_[g.index()] = g.incarnation();
      return;
    }
    // A part of a round this learner has completed: the sender (a member) still waits for
    // ours of that round, which it missed (its reader matched ours late): ours again.
    if (phase_ == Phase::kMember && g.round() <= completed_ && view_.count(g.index())) {
      for (const msg::Gradient& mine : sent_) {
        if (mine.round() == g.round()) {
          gradients_->write(mine, Clock::now() + std::chrono::seconds(1));
          ++resent_;
        }
      }
      return;
    }
    // Kept while joining too: the coordinator's first round can come before its state is read.
    // A member's only: a rival group's parts (its members not listing us) are no round of ours.
    if (g.round() <= completed_) return;
    if (phase_ == Phase::kMember && !view_.count(g.index()) && !(g.members() & bit(self_.index))) return;
    inbox_[{g.round(), g.index()}] = std::move(g);
    while (inbox_.size() > kMaxInbox) inbox_.erase(inbox_.begin());
  });
  return heard_group;
}

void LearnerGroup::drop(std::uint32_t index, const std::string& why) {
  if (index == self_.index || view_.erase(index) == 0) return;
  heard_at_.erase(index);
  dropped_at_[index] = round_;
  ++dropped_;
  core::log::warn() << "learner " << index << " left the group: " << why << "; " << view_.size() << " member(s) now"
                    << (coordinator_index() == self_.index ? ", this learner coordinating" : "");
}

void LearnerGroup::serve_joiners(const std::function<std::vector<std::uint8_t>()>& encode) {
  if (joiners_.empty()) return;
  if (coordinator_index() != self_.index) {
    joiners_.clear();  // the coordinator answers them; their hellos keep coming if it cannot
    return;
  }
  // Only once the joiners' readers have matched our writers (ours are volatile: what we write
  // before is lost to them; a part missed all the same is sent again, take()). Every other
  // member and every joiner: a reader each.
  const int readers = static_cast<int>(view_.size() - 1 + joiners_.size());
  if (gradients_->matched() < readers || states_->matched() < readers) return;
  const std::vector<std::uint8_t> bytes = encode();
  std::uint32_t joining = 0;  // every joiner of this call is told of the others too
  for (const auto& [index, incarnation] : joiners_) joining |= bit(index);
  for (const auto& [index, incarnation] : joiners_) {
    msg::LearnerState s;
    core::dds::stamp(self_, s);
    s.to_index(index);
    s.to_incarnation(incarnation);
    s.round(round_);
    s.members(mask() | joining);
    s.snapshot(bytes);
    if (!states_->write(s, Clock::now() + std::chrono::seconds(2))) {
      core::log::warn() << "the group's state for learner " << index << " could not be sent; it will ask again";
      continue;
    }
    view_[index] = incarnation;
    served_at_[index] = Clock::now();
    heard_at_[index] = Clock::now();
    ++joins_served_;
    core::log::info() << "learner " << index << " (incarnation " << incarnation << ") joins the group at round " << round_
                      << " (" << bytes.size() << " bytes of state)";
  }
  joiners_.clear();
}

LearnerGroup::Phase LearnerGroup::advance(const std::function<std::vector<std::uint8_t>()>& encode,
                                          const std::function<void(const std::vector<std::uint8_t>&)>& adopt) {
  const bool heard_group = take();
  const auto now = Clock::now();
  if (phase_ == Phase::kMember) {
    msg::LearnerState stale;
    while (state_reader_->take(stale)) {
    }  // states for joiners (every learner's reader gets them): not ours
    serve_joiners(encode);
    if (now - last_heartbeat_ >= options_.heartbeat) {
      send(kHello, {});
      last_heartbeat_ = now;
    }
    return phase_;
  }
  msg::LearnerState s;
  while (state_reader_->take(s)) {
    if ((options_.admit && !options_.admit(s.role(), s.index(), s.incarnation())) || s.run() != self_.run || s.role() != "learner" || s.index() >= static_cast<std::uint32_t>(options_.learners) ||
        s.to_index() != self_.index || s.to_incarnation() != self_.incarnation || !(s.members() & bit(self_.index))) {
      continue;
    }
    try {
      adopt(s.snapshot());
    } catch (const std::exception& e) {
      core::log::warn() << "the group's state from learner " << s.index() << " not taken: " << e.what();
      continue;  // our hellos go on: the coordinator answers again
    }
    round_ = completed_ = s.round();
    view_.clear();
    for (std::uint32_t i = 0; i < static_cast<std::uint32_t>(options_.learners); ++i) {
      if (s.members() & bit(i)) view_[i] = 0;
    }
    view_[s.index()] = s.incarnation();
    view_[self_.index] = self_.incarnation;
    phase_ = Phase::kMember;
    std::erase_if(inbox_, [&](const auto& m) { return m.first.first <= round_; });
    core::log::info() << "joined the group of " << view_.size() << " learners at round " << round_ << " with learner "
                      << s.index() << "'s state, after " << seconds(now - started_) << " s";
    return phase_;
  }
  if (heard_group) heard_group_ = true;
  // No group to join: learner 0 forms one at once (after listening for a running one), the
  // others only after a long silence, so that a fresh fleet is one group around learner 0.
  const Clock::duration alone = self_.index == 0 ? options_.listen : options_.alone_after;
  if (!heard_group_ && now - started_ >= alone) {
    view_ = {{self_.index, self_.incarnation}};
    phase_ = Phase::kMember;
    core::log::info() << "no group of learners heard in " << seconds(now - started_) << " s: this learner forms one";
    send(kHello, {});
    last_heartbeat_ = now;
    return phase_;
  }
  // Asking to join (members 0) only once every member the coordinator lists has been heard
  // here: their writers have matched our reader, so that no part of the rounds after the
  // join is lost to us (the topic is volatile).
  bool heard_all = listed_ != 0;  // and a group at all
  for (std::uint32_t i = 0; i < static_cast<std::uint32_t>(options_.learners); ++i) {
    if ((listed_ & bit(i)) && i != self_.index && !heard_from_.count(i)) heard_all = false;
  }
  if (heard_all && now - last_heartbeat_ >= options_.heartbeat) {
    send(kHello, {});
    last_heartbeat_ = now;
  }
  return phase_;
}

void LearnerGroup::combine(Op op, std::span<double> values) {
  if (phase_ != Phase::kMember) throw std::logic_error("LearnerGroup::combine before the learner joined its group");
  ++round_;
  send(static_cast<std::uint8_t>(op), values);
  const auto start = Clock::now();
  auto last_sent = start;
  // A member's part of this round: of the life we know (another life of that index is no
  // member; a member just listed by the coordinator is known by its first part).
  const auto message = [&](std::uint32_t index) -> const msg::Gradient* {
    const auto it = inbox_.find({round_, index});
    if (it == inbox_.end()) return nullptr;
    const auto member = view_.find(index);
    if (member == view_.end()) return nullptr;
    if (member->second == 0) member->second = it->second.incarnation();
    return member->second == it->second.incarnation() ? &it->second : nullptr;
  };
  for (;;) {
    take();
    // The coordinator lists the round's members: who it no longer lists has left, whom it
    // lists newly has joined.
    const std::uint32_t c = coordinator_index();
    if (c != self_.index) {
      if (const msg::Gradient* g = message(c)) {
        if (!(g->members() & bit(self_.index))) {
          throw Expelled("learner " + std::to_string(c) + ", the group's coordinator, no longer lists this learner (round " +
                         std::to_string(round_) + ")");
        }
        std::vector<std::uint32_t> gone;
        for (const auto& [index, incarnation] : view_) {
          if (!(g->members() & bit(index))) gone.push_back(index);
        }
        for (std::uint32_t index : gone) drop(index, "the coordinator no longer lists it");
        // (Not one this learner dropped in this round: the coordinator's list was written before
        // it timed the same member out.)
        for (std::uint32_t i = 0; i < static_cast<std::uint32_t>(options_.learners); ++i) {
          const auto dropped = dropped_at_.find(i);
          if ((g->members() & bit(i)) && !view_.count(i) && (dropped == dropped_at_.end() || dropped->second < round_)) {
            view_[i] = 0;
          }
        }
      }
    }
    std::vector<std::uint32_t> missing;
    for (const auto& [index, incarnation] : view_) {
      if (index != self_.index && message(index) == nullptr) missing.push_back(index);
    }
    if (missing.empty() && coordinator_index() == c) break;
    if (missing.empty()) continue;  // a new coordinator: read its list first
    const auto now = Clock::now();
    // Sent again while waiting: a peer whose reader matched ours only after we wrote (a
    // volatile topic) would otherwise never get it, and one that has completed the round
    // answers with its part again (take()); receivers keep one part per member and round.
    if (now - last_sent >= kResend) {
      gradients_->write(sent_.back(), Clock::now() + std::chrono::seconds(1));
      last_sent = now;
      ++resent_;
    }
    // Silent: nothing of it since the round started or since its newest message, whichever
    // is later. Absent: alive, but not in this round for `absent_timeout` (its data never
    // comes): the group does not wait for good; the coordinator alone decides that (the
    // members' rounds start at different times), and says so at once (below).
    bool dropped = false;
    for (std::uint32_t index : missing) {
      const auto heard = heard_at_.find(index);
      const Clock::time_point since = heard == heard_at_.end() ? start : std::max(start, heard->second);
      if (now - since >= options_.peer_timeout) {
        drop(index, "silent for " + std::to_string(seconds(options_.peer_timeout)) + " s (no part of round " +
                        std::to_string(round_) + ", no heartbeat)");
        dropped = true;
      } else if (c == self_.index && now - start >= options_.absent_timeout) {
        drop(index, "alive but absent from round " + std::to_string(round_) + " for " +
                        std::to_string(seconds(options_.absent_timeout)) + " s");
        dropped = true;
      }
    }
    if (dropped) {
      if (coordinator_index() == self_.index) {
        // Our part again with the round's members as they are now: a member still waiting for
        // one we dropped drops it too and combines the same parts as we do.
        sent_.back().members(mask());
        gradients_->write(sent_.back(), Clock::now() + std::chrono::seconds(1));
        last_sent = Clock::now();
      }
      continue;
    }
    if (options_.while_waiting) options_.while_waiting();
    if (options_.stop_pending && options_.stop_pending()) {
      wait_ms_ += std::chrono::duration<double, std::milli>(Clock::now() - start).count();
      throw Interrupted("a stop came while waiting for " + std::to_string(missing.size()) + " member(s) in round " +
                        std::to_string(round_));
    }
    signal_.wait_until(seen_, std::min(now + std::chrono::milliseconds(20), last_sent + kResend));
  }
  wait_ms_ += std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  // The round's members are those with the coordinator's weights; a learner without them is
  // no member at all.
  const std::uint32_t c = coordinator_index();
  const std::uint64_t reference = c == self_.index ? fingerprint_ : message(c)->weights_hash();
  if (fingerprint_ != reference) {
    throw Expelled("this learner's weights differ from those of learner " + std::to_string(c) +
                   ", the group's coordinator, at round " + std::to_string(round_));
  }
  parts_.clear();
  for (const auto& [index, incarnation] : view_) parts_.push_back({index, index == self_.index ? nullptr : message(index)});
  const RoundOutcome outcome = combine_round(op, values, fingerprint_, c, parts_, result_);
  if (!outcome.expelled.empty()) throw Expelled(outcome.expelled + " (round " + std::to_string(round_) + ")");
  std::copy(result_.begin(), result_.end(), values.begin());
  completed_ = round_;
  left_out_ += outcome.other_weights.size();
  malformed_ += outcome.malformed.size();
  nonfinite_ += outcome.nonfinite.size();
  // The coordinator's weights and update are the group's: a member with others must join again.
  if (c == self_.index) {
    for (std::uint32_t index : outcome.other_weights) drop(index, "its weights differ from this learner's");
    for (std::uint32_t index : outcome.malformed) {
      drop(index, "its part of round " + std::to_string(round_) + " is not of this learner's operation and length");
    }
  }
  std::erase_if(inbox_, [&](const auto& m) { return m.first.first <= round_; });
}

void LearnerGroup::counters(core::Metrics& out) const {
  out.push_back({"group.members", static_cast<double>(phase_ == Phase::kMember ? view_.size() : 0)});
  out.push_back({"group.coordinator", coordinator() ? 1.0 : 0.0});
  out.push_back({"group.round", static_cast<double>(round_)});
  out.push_back({"group.dropped", static_cast<double>(dropped_)});
  out.push_back({"group.joins_served", static_cast<double>(joins_served_)});
  out.push_back({"group.left_out", static_cast<double>(left_out_)});
  out.push_back({"group.malformed", static_cast<double>(malformed_)});
  out.push_back({"group.nonfinite", static_cast<double>(nonfinite_)});
  out.push_back({"group.ignored", static_cast<double>(ignored_)});
  out.push_back({"group.resent", static_cast<double>(resent_)});
  out.push_back({"group.refused", static_cast<double>(refused_)});
  out.push_back({"group.wait_ms", wait_ms_});
}

}  // namespace ddsrl::learner
