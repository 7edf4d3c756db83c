// The learner group's protocol over DDS (learner/node/learner_group.hpp), with its members on
// participants of their own in this process: forming around learner 0, the joiner taking the
// coordinator's state, exact combinations, a dead member dropped after the peer timeout and
// its restart joining again, a living member waiting for its data waited for (by a joiner it does not know yet too), the
// coordinator's death handing over, a member with other
// weights expelled, a member of another length left out and expelled, parts not finite left
// out by every member, and strangers' messages ignored.
// (tests/learner/gradient_sync_test.cpp: the group's DQN and PPO updates equal one learner's.)
#include "learner/node/learner_group.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <future>
#include <optional>
#include <thread>

#include "core/dds/participant.hpp"

using namespace ddsrl;
using learner::GradientSync;
using learner::LearnerGroup;
using Clock = std::chrono::steady_clock;

namespace {

const std::string kRun = "group-" + std::to_string(getpid());
const int kDomain = 50 + static_cast<int>(getpid() % 10);  // 50-59: no other test uses them (tests/CMakeLists.txt)

LearnerGroup::Options fast() {
  LearnerGroup::Options o;
  o.learners = 2;
  o.peer_timeout = std::chrono::milliseconds(800);
  o.listen = std::chrono::milliseconds(300);
  o.alone_after = std::chrono::seconds(20);
  o.heartbeat = std::chrono::milliseconds(50);
  return o;
}

struct Member {
  Member(std::uint32_t index, std::uint32_t incarnation, LearnerGroup::Options o = fast())
      : participant({DDSRL_SOURCE_DIR "/deploy/qos/default.xml", kDomain, kRun, "learner-" + std::to_string(index)}),
        group(participant, {kRun, "learner", index, incarnation}, o) {}
  LearnerGroup::Phase advance() {
    return group.advance([this] { return state; }, [this](const std::vector<std::uint8_t>& b) { adopted = b; });
    }
  double counter(const std::string& name) const {
    core::Metrics m;
    group.counters(m);
    for (const auto& c : m) {
      if (c.name == name) return c.value;
    }
    return NAN;
  }
  core::dds::Participant participant;
  LearnerGroup group;
  std::vector<std::uint8_t> state = {7, 7, 7};  // what it hands a joiner
  std::optional<std::vector<std::uint8_t>> adopted;
};

// Advances every member (advance() never blocks) until each is a member of a group of `size`,
// or 30 s pass.
bool form(const std::vector<Member*>& members, int size) {
  const auto deadline = Clock::now() + std::chrono::seconds(30);
  while (Clock::now() < deadline) {
    bool all = true;
    for (Member* m : members) {
      all = m->advance() == LearnerGroup::Phase::kMember && m->group.members() == size && all;
    }
    if (all) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));  // polling a condition, with a deadline
  }
  return false;
}

// One combine() of each member at once (threads); their values after it.
std::vector<std::vector<double>> together(const std::vector<Member*>& members, GradientSync::Op op,
                                          std::vector<std::vector<double>> values) {
  std::vector<std::future<void>> done;
  for (std::size_t i = 0; i < members.size(); ++i) {
    done.push_back(std::async(std::launch::async, [&, i] { members[i]->group.combine(op, values[i]); }));
  }
  for (auto& d : done) d.get();
  return values;
}

TEST(LearnerGroup, FormsAroundLearnerZeroAndCombinesExactly) {
  Member m1(1, 11), m0(0, 10);  // learner 1 first: it waits for learner 0's group
  m0.state = {1, 2, 3, 4};
  ASSERT_TRUE(form({&m0, &m1}, 2));
  EXPECT_TRUE(m0.group.coordinator());
  EXPECT_FALSE(m1.group.coordinator());
  ASSERT_TRUE(m1.adopted.has_value()) << "the joiner took the coordinator's state";
  EXPECT_EQ(*m1.adopted, m0.state);
  EXPECT_FALSE(m0.adopted.has_value()) << "learner 0 formed the group with its own state";
  EXPECT_EQ(m0.counter("group.joins_served"), 1);
  for (int r = 0; r < 30; ++r) {
    const double x = r * 0.25;
    auto sum = together({&m0, &m1}, GradientSync::Op::kSum, {{1.0, x, -3.0}, {2.0, x, 0.5}});
    EXPECT_EQ(sum[0], (std::vector<double>{3.0, 2 * x, -2.5}));
    EXPECT_EQ(sum[1], sum[0]);
    auto mean = together({&m0, &m1}, GradientSync::Op::kMean, {{1.0, x}, {2.0, -x}});
    EXPECT_EQ(mean[0], (std::vector<double>{1.5, 0.0}));
    EXPECT_EQ(mean[1], mean[0]);
    auto max = together({&m0, &m1}, GradientSync::Op::kMax, {{-1.0, 5.0}, {-2.0, 7.0}});
    EXPECT_EQ(max[0], (std::vector<double>{-1.0, 7.0}));
    EXPECT_EQ(max[1], max[0]);
  }
  EXPECT_EQ(m0.group.round(), 90u);
  EXPECT_EQ(m1.group.round(), 90u);
  EXPECT_EQ(m0.counter("group.dropped"), 0);
  EXPECT_EQ(m1.counter("group.dropped"), 0);
}

TEST(LearnerGroup, ADeadMemberIsDroppedAndItsRestartJoinsAgain) {
  Member m0(0, 20);
  auto m1 = std::make_unique<Member>(1, 21);
  ASSERT_TRUE(form({&m0, m1.get()}, 2));
  together({&m0, m1.get()}, GradientSync::Op::kSum, {{1.0}, {1.0}});
  m1.reset();  // its process is gone
  const auto start = Clock::now();
  std::vector<double> v = {5.0};
  m0.group.combine(GradientSync::Op::kSum, v);
  EXPECT_EQ(v, std::vector<double>{5.0}) << "the round completes with the living member's values";
  EXPECT_GE(Clock::now() - start, fast().peer_timeout);
  EXPECT_EQ(m0.group.members(), 1);
  EXPECT_EQ(m0.counter("group.dropped"), 1);
  EXPECT_TRUE(m0.group.coordinator());
  // Its restart (a new incarnation) joins with the group's state, at the group's round.
  m0.state = {9, 9};
  Member again(1, 22);
  ASSERT_TRUE(form({&m0, &again}, 2));
  ASSERT_TRUE(again.adopted.has_value());
  EXPECT_EQ(*again.adopted, m0.state);
  EXPECT_EQ(again.group.round(), m0.group.round());
  auto sum = together({&m0, &again}, GradientSync::Op::kSum, {{1.0}, {2.0}});
  EXPECT_EQ(sum[0], std::vector<double>{3.0});
  EXPECT_EQ(sum[1], std::vector<double>{3.0});
}

TEST(LearnerGroup, ALivingMemberWaitingForItsDataIsWaitedFor) {
  // An on-policy learner whose actor is restarting has no rollouts for a while: it is between
  // updates, only advance() runs (heartbeats). The member already in the round must wait for
  // it rather than time it out: as one learner waits for its actors (a secured fleet's actor
  // restarts after an 8 s handshake stall, README).
  Member m0(0, 30), m1(1, 31);
  ASSERT_TRUE(form({&m0, &m1}, 2));
  together({&m0, &m1}, GradientSync::Op::kSum, {{1.0}, {1.0}});
  const auto start = Clock::now();
  std::vector<double> v0 = {2.0};
  auto in_round = std::async(std::launch::async, [&] { m0.group.combine(GradientSync::Op::kSum, v0); });
  const auto late = start + 3 * fast().peer_timeout;  // 2.4 s, three peer timeouts
  while (Clock::now() < late) {
    ASSERT_EQ(m1.advance(), LearnerGroup::Phase::kMember);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));  // the member's loop, polling
  }
  std::vector<double> v1 = {3.0};
  m1.group.combine(GradientSync::Op::kSum, v1);
  in_round.get();
  EXPECT_EQ(v0, std::vector<double>{5.0}) << "the round had both members' values";
  EXPECT_EQ(v1, std::vector<double>{5.0});
  EXPECT_EQ(m0.counter("group.dropped"), 0);
  EXPECT_EQ(m0.group.members(), 2);
  // Once it stops answering altogether (no heartbeat either), it is dropped after the timeout.
  const auto quiet = Clock::now();
  std::vector<double> v = {4.0};
  m0.group.combine(GradientSync::Op::kSum, v);
  EXPECT_GE(Clock::now() - quiet, fast().peer_timeout);
  EXPECT_EQ(v, std::vector<double>{4.0});
  EXPECT_EQ(m0.counter("group.dropped"), 1);
}

TEST(LearnerGroup, AStopEndsTheWaitInARound) {
  // A stop (a signal, a stop Control) must not wait for a member that may be a minute away
  // (absent_timeout): combine() asks stop_pending() as it waits and gives up with Interrupted.
  LearnerGroup::Options o = fast();
  std::atomic<bool> stop{false};
  std::atomic<int> asked{0};
  o.stop_pending = [&] {
    ++asked;
    return stop.load();
  };
  Member m0(0, 35, o), m1(1, 36);
  ASSERT_TRUE(form({&m0, &m1}, 2));
  together({&m0, &m1}, GradientSync::Op::kSum, {{1.0}, {1.0}});
  std::vector<double> v0 = {2.0};
  auto in_round = std::async(std::launch::async, [&] { m0.group.combine(GradientSync::Op::kSum, v0); });
  // Learner 1 lives on (heartbeats) but does not enter the round; m0 waits, asking.
  const auto deadline = Clock::now() + std::chrono::seconds(10);
  while (asked.load() < 5 && Clock::now() < deadline) {
    ASSERT_EQ(m1.advance(), LearnerGroup::Phase::kMember);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));  // the member's loop, polling
  }
  ASSERT_GE(asked.load(), 5) << "combine() asks whether to stop while it waits";
  ASSERT_EQ(in_round.wait_for(std::chrono::seconds(0)), std::future_status::timeout) << "it still waits";
  const auto stopped = Clock::now();
  stop = true;
  EXPECT_THROW(in_round.get(), LearnerGroup::Interrupted);
  EXPECT_LT(Clock::now() - stopped, std::chrono::seconds(1)) << "at once, not after a timeout";
  EXPECT_EQ(v0, std::vector<double>{2.0}) << "the values are left as they were";
  EXPECT_EQ(m0.counter("group.dropped"), 0) << "nobody was dropped for it";
}

TEST(LearnerGroup, AJoinerWaitsForAMemberThatDoesNotKnowItYet) {
  // Learner 2 joins a running group of 0 and 1 while 1 is between updates, waiting for its data:
  // 1 learns of 2 only from the coordinator's next round, so its heartbeats do not list 2 yet.
  // They list the coordinator, a member 2 knows: 2 must take them as 1's life and wait, as the
  // coordinator does; timing 1 out would make 2 combine other parts than 0 and 1.
  LearnerGroup::Options three = fast();
  three.learners = 3;
  Member m0(0, 90, three), m1(1, 91, three);
  ASSERT_TRUE(form({&m0, &m1}, 2));
  Member m2(2, 92, three);
  const auto deadline = Clock::now() + std::chrono::seconds(30);
  while (!(m2.advance() == LearnerGroup::Phase::kMember && m0.group.members() == 3) && Clock::now() < deadline) {
    m0.advance();
    m1.advance();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));  // polling a condition, with a deadline
  }
  ASSERT_EQ(m2.group.members(), 3);
  ASSERT_EQ(m1.group.members(), 2) << "learner 1 has not heard of learner 2 yet";
  std::vector<double> v0 = {1.0}, v2 = {4.0};
  auto r0 = std::async(std::launch::async, [&] { m0.group.combine(GradientSync::Op::kSum, v0); });
  auto r2 = std::async(std::launch::async, [&] { m2.group.combine(GradientSync::Op::kSum, v2); });
  const auto late = Clock::now() + 3 * three.peer_timeout;
  while (Clock::now() < late) {
    m1.advance();  // alive, between updates
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::vector<double> v1 = {2.0};
  m1.group.combine(GradientSync::Op::kSum, v1);
  r0.get();
  r2.get();
  EXPECT_EQ(v0, std::vector<double>{7.0});
  EXPECT_EQ(v1, std::vector<double>{7.0});
  EXPECT_EQ(v2, std::vector<double>{7.0}) << "the joiner combined the same parts";
  EXPECT_EQ(m2.counter("group.dropped"), 0);
  EXPECT_EQ(m0.counter("group.dropped"), 0);
}

TEST(LearnerGroup, OfThreeTheTwoLivingGoOnTogether) {
  // Both survivors time the dead one out in the same round; neither takes it back from the
  // coordinator's list of that round (written before the timeout), so neither spins.
  LearnerGroup::Options three = fast();
  three.learners = 3;
  Member m0(0, 80, three), m1(1, 81, three);
  auto m2 = std::make_unique<Member>(2, 82, three);
  ASSERT_TRUE(form({&m0, &m1, m2.get()}, 3));
  auto sum = together({&m0, &m1, m2.get()}, GradientSync::Op::kSum, {{1.0}, {2.0}, {4.0}});
  EXPECT_EQ(sum[0], std::vector<double>{7.0});
  EXPECT_EQ(sum[2], std::vector<double>{7.0});
  m2.reset();
  const auto start = Clock::now();
  sum = together({&m0, &m1}, GradientSync::Op::kSum, {{1.0}, {2.0}});
  EXPECT_EQ(sum[0], std::vector<double>{3.0});
  EXPECT_EQ(sum[1], std::vector<double>{3.0});
  EXPECT_LT(Clock::now() - start, 3 * fast().peer_timeout) << "the round ended at about the peer timeout";
  EXPECT_EQ(m0.group.members(), 2);
  EXPECT_EQ(m1.group.members(), 2);
  for (int r = 0; r < 5; ++r) {  // and the next rounds are the two's, without waiting
    sum = together({&m0, &m1}, GradientSync::Op::kMax, {{1.0}, {2.0}});
    EXPECT_EQ(sum[0], std::vector<double>{2.0});
    EXPECT_EQ(sum[1], std::vector<double>{2.0});
  }
  EXPECT_EQ(m1.counter("group.dropped"), 1);
}

TEST(LearnerGroup, TheCoordinatorsDeathHandsTheGroupToTheNext) {
  auto m0 = std::make_unique<Member>(0, 30);
  Member m1(1, 31);
  ASSERT_TRUE(form({m0.get(), &m1}, 2));
  together({m0.get(), &m1}, GradientSync::Op::kSum, {{1.0}, {1.0}});
  EXPECT_FALSE(m1.group.coordinator());
  m0.reset();
  std::vector<double> v = {4.0};
  m1.group.combine(GradientSync::Op::kMean, v);
  EXPECT_EQ(v, std::vector<double>{4.0});
  EXPECT_TRUE(m1.group.coordinator()) << "the lowest index alive publishes now";
  EXPECT_EQ(m1.group.members(), 1);
}

TEST(LearnerGroup, AMemberWithOtherWeightsIsExpelled) {
  Member m0(0, 40), m1(1, 41);
  ASSERT_TRUE(form({&m0, &m1}, 2));
  m0.group.begin_update(1111);
  m1.group.begin_update(2222);  // its weights are not the group's
  std::vector<double> a = {1.0}, b = {2.0};
  auto other = std::async(std::launch::async, [&] { m1.group.combine(GradientSync::Op::kSum, b); });
  m0.group.combine(GradientSync::Op::kSum, a);
  EXPECT_THROW(other.get(), LearnerGroup::Expelled);
  EXPECT_EQ(a, std::vector<double>{1.0}) << "the coordinator combines without it";
  EXPECT_EQ(m0.group.members(), 1);
  EXPECT_EQ(m0.counter("group.left_out"), 1);
}

TEST(LearnerGroup, AMemberOfAnotherLengthIsLeftOutAndExpelled) {
  // Another length (or operation) in one round: that member's update is not the group's. The
  // coordinator leaves its part out and drops it; the member, whose part is not the
  // coordinator's, is expelled (its restart joins with the group's state). Nobody else exits.
  Member m0(0, 50), m1(1, 51);
  ASSERT_TRUE(form({&m0, &m1}, 2));
  std::vector<double> a = {1.0, 2.0, 3.0}, b = {1.0, 2.0};
  auto other = std::async(std::launch::async, [&] { m1.group.combine(GradientSync::Op::kSum, b); });
  m0.group.combine(GradientSync::Op::kSum, a);
  EXPECT_EQ(a, (std::vector<double>{1.0, 2.0, 3.0})) << "the round has the coordinator's values only";
  EXPECT_EQ(m0.counter("group.malformed"), 1);
  EXPECT_EQ(m0.counter("group.dropped"), 1);
  EXPECT_EQ(m0.group.members(), 1);
  try {
    other.get();
    ADD_FAILURE() << "learner 1 combined 2 values with the coordinator's 3";
  } catch (const LearnerGroup::Expelled& e) {
    EXPECT_NE(std::string(e.what()).find("combined 3 values"), std::string::npos) << e.what();
  }
}

TEST(LearnerGroup, APartWithAValueNotFiniteIsLeftOutByEveryMember) {
  // A NaN or infinity would poison every member's weights: every member leaves that part out,
  // its own included, so that all make the same update of the finite parts.
  Member m0(0, 60), m1(1, 61);
  ASSERT_TRUE(form({&m0, &m1}, 2));
  auto mean = together({&m0, &m1}, GradientSync::Op::kMean, {{1.0, 2.0}, {NAN, 4.0}});
  EXPECT_EQ(mean[0], (std::vector<double>{1.0, 2.0}));
  EXPECT_EQ(mean[1], mean[0]);
  EXPECT_EQ(m0.counter("group.nonfinite"), 1);
  EXPECT_EQ(m1.counter("group.nonfinite"), 1);
  auto none = together({&m0, &m1}, GradientSync::Op::kSum, {{INFINITY}, {NAN}});
  EXPECT_TRUE(std::isnan(none[0][0]) && std::isnan(none[1][0])) << "no finite part: NaN in every member";
  EXPECT_EQ(m0.group.members(), 2) << "a part not finite is no reason to drop its member";
}

TEST(LearnerGroup, OfTwoGroupsTheOneAroundTheHigherIndexLeaves) {
  // Learner 0 formed a group and went quiet (no heartbeats: it is not advanced), so learner 1
  // heard none and formed its own: two groups, two publishers.
  Member m0(0, 70);
  ASSERT_TRUE(form({&m0}, 1));
  LearnerGroup::Options quick = fast();
  quick.alone_after = std::chrono::milliseconds(300);
  Member m1(1, 71, quick);
  const auto deadline = Clock::now() + std::chrono::seconds(10);
  while (m1.advance() != LearnerGroup::Phase::kMember && Clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_EQ(m1.group.phase(), LearnerGroup::Phase::kMember);
  ASSERT_TRUE(m1.group.coordinator());
  // Once each hears the other, learner 1 leaves (its restart joins learner 0's group); learner
  // 0's group goes on.
  bool left = false;
  while (!left && Clock::now() < deadline) {
    m0.advance();
    try {
      m1.advance();
    } catch (const LearnerGroup::Expelled& e) {
      left = true;
      EXPECT_NE(std::string(e.what()).find("learner 0"), std::string::npos) << e.what();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_TRUE(left) << "learner 1 left its group for learner 0's";
  EXPECT_TRUE(m0.group.coordinator());
  EXPECT_EQ(m0.group.members(), 1);
}

TEST(LearnerGroup, StrangersAreIgnoredAndChangeNothing) {
  Member m0(0, 60);
  ASSERT_TRUE(form({&m0}, 1));
  core::dds::Participant stranger({DDSRL_SOURCE_DIR "/deploy/qos/default.xml", kDomain, kRun, "stranger"});
  auto w = stranger.writer<msg::Gradient>(core::dds::profile::kGroupWriter);
  ASSERT_TRUE(w->wait_for_matched(1, Clock::now() + std::chrono::seconds(10)));
  const auto forged = [&](const std::string& run, const std::string& role, std::uint32_t index, std::uint8_t op) {
    msg::Gradient g;
    g.run(run);
    g.role(role);
    g.index(index);
    g.incarnation(1);
    g.round(1);
    g.members(0xffffffffu);
    g.op(op);
    g.values(std::vector<double>(1000, 1e300));
    return g;
  };
  // Another run's, an actor's, an index beyond fleet.learners, an operation that does not
  // exist, and this learner's own index.
  for (const msg::Gradient& g : {forged("other", "learner", 1, 0), forged(kRun, "actor", 1, 0), forged(kRun, "learner", 9, 0),
                                 forged(kRun, "learner", 1, 7), forged(kRun, "learner", 0, 0)}) {
    ASSERT_TRUE(w->write(g, Clock::now() + std::chrono::seconds(2)));
  }
  const auto deadline = Clock::now() + std::chrono::seconds(10);
  while (m0.counter("group.ignored") < 5 && Clock::now() < deadline) {
    m0.advance();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_EQ(m0.counter("group.ignored"), 5);
  std::vector<double> v = {2.0};
  m0.group.combine(GradientSync::Op::kSum, v);
  EXPECT_EQ(v, std::vector<double>{2.0});
  EXPECT_EQ(m0.group.members(), 1);
}

TEST(LearnerGroup, IndicesAndSizesOutOfRangeAreRefused) {
  core::dds::Participant p({DDSRL_SOURCE_DIR "/deploy/qos/default.xml", kDomain, kRun, "refused"});
  LearnerGroup::Options o = fast();
  EXPECT_THROW(LearnerGroup(p, {kRun, "learner", 2, 1}, o), std::invalid_argument);
  o.learners = 1;
  EXPECT_THROW(LearnerGroup(p, {kRun, "learner", 0, 1}, o), std::invalid_argument);
  o.learners = LearnerGroup::kMaxLearners + 1;
  EXPECT_THROW(LearnerGroup(p, {kRun, "learner", 0, 1}, o), std::invalid_argument);
}

}  // namespace
