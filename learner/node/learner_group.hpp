// The learner processes of one run that train one model together (`fleet.learners: L`,
// learner/gradient_sync.hpp over DDS): each learner draws its own batches, and at every point
// where an update's arithmetic spans the whole batch the group combines its members' values
// (Gradient messages on ddsrl/gradient), so that every member makes the same update and their
// weights stay identical. The member with the lowest index is the coordinator: it publishes
// the run's Parameters, and its weights are the group's.
//
// Membership, and why it stays consistent:
//   - A round is one combine() call; its number rises by one in every member alike. Every
//     member sends its values with the fingerprint of its weights at the update's start and
//     waits for the coordinator's values and those of every member the coordinator lists.
//   - A member silent for `peer_timeout` while the others wait in a round (neither its part
//     nor its heartbeat came: its process died, or it hangs) is dropped; so is one the
//     coordinator no longer lists. One that is alive (its messages list us) but not in the
//     round yet, waiting for its data (an on-policy learner whose actor restarts), is waited
//     for, as one learner waits for its actors, up to `absent_timeout`. A member whose
//     fingerprint differs
//     from the coordinator's is left out of the round; if that is this learner, combine()
//     throws Expelled: its weights are no longer the group's (a lost part, a dropped member's
//     values seen by some and not others), and only the group's state makes it a member again.
//   - A learner that starts (fresh, restarted, or expelled and restarted) never trusts its own
//     state: it listens for a group and asks to join (hello); the coordinator answers, between
//     two updates, with its whole learner state (LearnerState: learner/learner_snapshot's
//     encoding), and the joiner continues from it at the coordinator's round. Learner 0 forms
//     a group of its own when it hears none within `listen`; any other learner only after
//     `alone_after`, so a fresh fleet starts as one group around learner 0.
//   - Two groups (each timed the other out, or a restarted member heard none and formed its
//     own): the members of the one less far on (fewer rounds; at equal rounds, around the
//     higher index) leave it (Expelled) and their restarts join the other.
// So a group of two loses at most `peer_timeout` of training per silent member when a learner
// dies, and the launcher's restart of it joins again with the group's weights.
//
// Not thread-safe: one node loop thread calls everything. Blocking: combine() waits for the
// other members (at most peer_timeout per silent member, at most absent_timeout for a living
// one); advance() never blocks.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <memory>
#include <stdexcept>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/dds/node.hpp"
#include "core/dds/participant.hpp"
#include "core/metrics.hpp"
#include "learner/gradient_sync.hpp"
#include "learner/node/group_round.hpp"

namespace ddsrl::learner {

// Fingerprint of a model's weights (FNV-1a 64 over their bit patterns): equal in two learners exactly
// when their weights are bit for bit the same (but for hash collisions).
std::uint64_t weights_fingerprint(std::span<const float> weights);

class LearnerGroup final : public GradientSync {
 public:
  using Clock = std::chrono::steady_clock;
  static constexpr int kMaxLearners = 8;  // fleet.learners; the members mask is 32 bits

  struct Options {
    int learners = 2;  // L: learner indices 0 .. L - 1 may be members
    Clock::duration peer_timeout = std::chrono::seconds(5);
    // A member alive (its heartbeats come) but not in a round this long is dropped all the same:
    // longer than an actor's restart after a secured start's 8 s handshake stall, or the
    // launcher's stall bound (10 s) and a restart, for which the group waits.
    Clock::duration absent_timeout = std::chrono::seconds(60);
    // Learner 0 forms a group of its own after hearing none for this long; a restarted one
    // (its node restored a snapshot) listens longer, for the running group it was one of is
    // found only once discovery has matched it anew (Fast DDS's endpoint discovery can take a
    // heartbeat period, 3 s, to repair a lost announcement).
    Clock::duration listen = std::chrono::milliseconds(1500);
    Clock::duration alone_after = std::chrono::seconds(20);    // any other learner, after this
    Clock::duration heartbeat = std::chrono::milliseconds(250);
    // Whether (role, index, incarnation) may speak for its learner index (the node's
    // IdentityGate: a second process claiming a listed learner is refused); empty: anyone.
    std::function<bool(const std::string&, std::uint32_t, std::uint32_t)> admit;
    // Called about every 20 ms while combine() waits for other members (the node's Status
    // heartbeat: a wait lasts as long as a member alive needs for its data); may be empty.
    std::function<void()> while_waiting;
    // Asked as often: whether the process is to stop (a signal, a stop Control); then combine()
    // throws Interrupted rather than wait on. May be empty.
    std::function<bool()> stop_pending;
  };

  // combine() gave up waiting because the process is to stop (Options::stop_pending). The
  // update it was part of is left unfinished: the weights are those of this learner's last
  // completed round (an update of several rounds, PPO's minibatches, may be partly made), and
  // another member may have completed one round more before its own stop.
  class Interrupted : public std::runtime_error {
   public:
    using std::runtime_error::runtime_error;
  };

  // This learner can no longer be a member; the message says why. Its process should exit
  // (not 0), so that its restart joins the group again.
  class Expelled : public std::runtime_error {
   public:
    using std::runtime_error::runtime_error;
  };

  // Creates the group's writers and readers on `participant` (which must outlive the group).
  // Throws std::invalid_argument for learners outside 2..kMaxLearners or self.index >= learners,
  // core::dds::DdsError as Participant does.
  LearnerGroup(core::dds::Participant& participant, core::dds::NodeId self, Options options);
  ~LearnerGroup() override;

  enum class Phase { kJoining, kMember };
  // One look at the group's topics, from the node's loop between two updates; never blocks.
  //   Joining: says hello; when the group's state for this learner arrives, calls
  //   `adopt(bytes)` (which must replace the learner's whole state, or throw: the group is
  //   then joined again later) and becomes a member; when no group is heard (`listen`, or
  //   `alone_after` for indices above 0), becomes a member alone with its own state.
  //   Member: heartbeats; the coordinator answers the learners asking to join with
  //   `encode()` (the learner's whole state as it is now) and lists them from its next round.
  // Returns the phase after the call.
  Phase advance(const std::function<std::vector<std::uint8_t>()>& encode,
                const std::function<void(const std::vector<std::uint8_t>&)>& adopt);
  Phase phase() const { return phase_; }

  // Before each update of a member: the fingerprint of its weights (weights_fingerprint) that
  // the update's rounds carry.
  void begin_update(std::uint64_t fingerprint) { fingerprint_ = fingerprint; }

  // GradientSync, the arithmetic in group_round.hpp. Throws Expelled (above), also when the
  // coordinator's part is of another operation or length than this learner's (this learner's
  // update is not the group's). A member's part of another operation or length, or with a value
  // that is not finite, is left out of the round (group.malformed, group.nonfinite); the
  // coordinator drops a malformed one's sender, which then joins again.
  void combine(Op op, std::span<double> values) override;

  // Whether this learner publishes the run's Parameters: it is a member and the lowest index
  // among them.
  bool coordinator() const;
  int members() const { return static_cast<int>(view_.size()); }
  std::uint64_t round() const { return round_; }
  // Counters for the learner's Status ("group.*").
  void counters(core::Metrics& out) const;

 private:
  struct Heard {
    msg::Gradient message;
    Clock::time_point at;
  };
  void send(std::uint8_t op, std::span<const double> values);
  // Takes every waiting Gradient: hellos (join requests, heartbeats), and round values kept in
  // inbox_ by (round, index). Returns whether a running group (a member's message) was heard.
  bool take();
  std::uint32_t coordinator_index() const;
  std::uint32_t mask() const;
  void drop(std::uint32_t index, const std::string& why);
  void serve_joiners(const std::function<std::vector<std::uint8_t>()>& encode);

  core::dds::Participant& participant_;
  core::dds::NodeId self_;
  Options options_;
  core::dds::Signal signal_;
  std::uint64_t seen_ = 0;
  std::unique_ptr<core::dds::Writer<msg::Gradient>> gradients_;
  std::unique_ptr<core::dds::Reader<msg::Gradient>> gradient_reader_;
  std::unique_ptr<core::dds::Writer<msg::LearnerState>> states_;
  std::unique_ptr<core::dds::Reader<msg::LearnerState>> state_reader_;

  Phase phase_ = Phase::kJoining;
  Clock::time_point started_ = Clock::now(), last_heartbeat_{};
  bool heard_group_ = false;  // while joining: a member of a running group was heard
  std::set<std::uint32_t> heard_from_;  // while joining: members heard
  std::uint32_t listed_ = 0, listed_by_ = std::numeric_limits<std::uint32_t>::max();  // the lowest member's list
  std::map<std::uint32_t, std::uint32_t> view_;  // member index -> incarnation (0: not heard yet)
  std::map<std::uint32_t, std::uint32_t> joiners_;  // asking to join: index -> incarnation
  std::map<std::uint32_t, Clock::time_point> served_at_;  // when each was last sent the state
  std::map<std::uint32_t, Clock::time_point> heard_at_;   // each member's newest message (liveness)
  std::map<std::uint32_t, std::uint64_t> dropped_at_;     // the round each member was last dropped in
  static constexpr Clock::duration kServeAgain = std::chrono::seconds(1);
  std::map<std::pair<std::uint64_t, std::uint32_t>, msg::Gradient> inbox_;  // (round, index)
  static constexpr std::size_t kMaxInbox = 256;
  std::uint64_t round_ = 0, completed_ = 0, fingerprint_ = 0;  // completed_: the last round done
  std::deque<msg::Gradient> sent_;  // this learner's parts of its last rounds, for peers that missed them
  static constexpr std::size_t kSentKept = 4;
  std::vector<double> result_;
  std::vector<RoundPart> parts_;  // a round's, kept so that rounds do not allocate
  // Status.
  std::uint64_t dropped_ = 0, joins_served_ = 0, left_out_ = 0, malformed_ = 0, nonfinite_ = 0, ignored_ = 0, resent_ = 0,
                refused_ = 0;
  static constexpr Clock::duration kResend = std::chrono::milliseconds(200);  // a part not answered this long
  double wait_ms_ = 0;  // in combine(), waiting for the others
};

}  // namespace ddsrl::learner
