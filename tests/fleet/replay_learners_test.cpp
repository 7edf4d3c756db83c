// A real ReplayService in the test process (stepped by the test, on a DDS domain and run of each
// test's own) serving data-parallel learners (ReplayServiceOptions::learners, fleet.learners),
// the test's own participant playing the learners and the actors: learner k's replies go on its
// own topic (ddsrl/sample_reply/learner-k) and nowhere else, a learner index beyond the count is
// refused and counted, a learner whose reader has not matched holds back only its own requests,
// on-policy a learner gets only the rollouts of its own actors (actor % learners) and waits for
// them without holding back another learner that has some, and queued rollouts survive a
// snapshot restored under another learner count. One learner is served as before: on
// ddsrl/sample_reply, whatever its index.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/dds/participant.hpp"
#include "core/dds/wire.hpp"
#include "replay/service/replay_service.hpp"
#include "cartpole_chunk.hpp"

using namespace ddsrl;
using core::dds::Clock;
namespace profile = core::dds::profile;

namespace {

constexpr const char* kQos = DDSRL_SOURCE_DIR "/deploy/qos/default.xml";

std::string run_name(const char* what) { return std::string("learners-") + what + "-" + std::to_string(getpid()); }

// A replay of `learners` learners for CartPole: on-policy a queue of 16 chunks, else one
// uniform table that samples from its first item on, with no samples-per-insert ratio.
replay::ReplayServiceOptions replay_options(const std::string& run, int domain, int learners, bool on_policy,
                                            const std::string& snapshot_dir = "") {
  replay::ReplayServiceOptions o;
  o.dds = {kQos, domain, run, "replay-under-test"};
  o.id = {run, "replay", 0, 1};
  o.learners = learners;
  o.expect.run = run;
  o.expect.obs_dim = 4;
  o.expect.action_dim = 1;
  o.expect.num_actions = 2;
  o.expect.on_policy = on_policy;
  if (on_policy) {
    o.queue = true;
    o.queue_capacity = 16;
  } else {
    replay::TableOptions t;
    t.capacity = 1000;
    t.rate_limiter.min_size_to_sample = 1;
    t.rate_limiter.samples_per_insert = 0;
    o.tables.push_back(t);
  }
  o.snapshot_dir = snapshot_dir;
  o.snapshot_seconds = 0;
  return o;
}

// A chunk of 8 CartPole steps of actor `actor` (incarnation 1), one env; on-policy a rollout.
msg::Experience chunk_of(const std::string& run, std::uint32_t actor, std::uint64_t number, bool on_policy) {
  return testing_fleet::cartpole_chunk(run, number, 8, on_policy, actor);
}

// The test's side: a participant with an actor's experience writer, the learners' request
// writer and a reply reader per learner topic (made on demand), polled while the service is
// stepped.
class Peers {
 public:
  Peers(const std::string& run, int domain)
      : run_(run), me_({kQos, domain, run, "learners-test"}),
        experience_(me_.writer<msg::Experience>(profile::kExperienceWriter)),
        requests_(me_.writer<msg::SampleRequest>(profile::kRequestWriter)) {}

  // A reader on learner k's reply topic (k < 0: the replies' own topic, ddsrl/sample_reply).
  void listen(int k) {
    replies_[k] = me_.reader<msg::SampleReply>(profile::kReplyReader, &signal_,
                                                k < 0 ? core::dds::Subtopic{} : core::dds::Subtopic::learner(k));
  }
  core::dds::Reader<msg::SampleReply>& reader(int k) { return *replies_.at(k); }
  // The replies taken so far from learner k's topic, by request id.
  std::map<std::uint64_t, msg::SampleReply>& got(int k) { return got_[k]; }

  bool send(const msg::Experience& c) { return experience_->write(c, Clock::now() + std::chrono::seconds(5)); }
  bool ask(std::uint32_t learner, std::uint64_t id, const std::string& table, std::uint32_t batch) {
    msg::SampleRequest r;
    r.run(run_);
    r.role("learner");
    r.index(learner);
    r.incarnation(1);
    r.request_id(id);
    r.table(table);
    r.batch_size(batch);
    return requests_->write(r, Clock::now() + std::chrono::seconds(5));
  }

  // Steps `service` and takes what came until `holds` (true) or 30 s passed (false, a failure
  // naming `what` and the service's counters).
  bool until(replay::ReplayService& service, const std::function<bool()>& holds, const std::string& what) {
    const auto deadline = Clock::now() + std::chrono::seconds(30);
    while (Clock::now() < deadline) {
      service.step();
      for (auto& [k, reader] : replies_) {
        msg::SampleReply r;
        while (reader->take(r)) got_[k][r.request_id()] = r;
      }
      if (holds()) return true;
      // The service's readers wake a signal of its own: come back soon whatever arrives here.
      signal_.wait_until(seen_, std::min(deadline, Clock::now() + std::chrono::milliseconds(5)));
    }
    ADD_FAILURE() << "waited in vain for " << what << "; replay counters: " << dump(service);
    return false;
  }
  // The service's endpoints for the actor and the learners were matched (but those of the
  // reply topics in `unserved`, which the service has no writer on).
  bool matched(replay::ReplayService& service, const std::set<int>& unserved = {}) {
    return until(
        service,
        [&] {
          bool all = experience_->matched() > 0 && requests_->matched() > 0;
          for (auto& [k, reader] : replies_) all = all && (unserved.count(k) > 0 || reader->matched() > 0);
          return all;
        },
        "the replay's endpoints to match");
  }

  static core::Metrics counters(replay::ReplayService& service) {
    msg::Status s;
    service.fill_status(s);
    return core::dds::wire::counters_of(s);
  }
  // A counter of the service's Status; -1 when it has none of that name.
  static double counter(replay::ReplayService& service, const std::string& name) {
    for (const core::Metric& m : counters(service)) {
      if (m.name == name) return m.value;
    }
    return -1;
  }
  static std::string dump(replay::ReplayService& service) {
    std::string out;
    for (const core::Metric& m : counters(service)) out += m.name + "=" + std::to_string(m.value) + " ";
    return out;
  }

 private:
  std::string run_;
  core::dds::Participant me_;
  core::dds::Signal signal_;
  std::uint64_t seen_ = 0;
  std::unique_ptr<core::dds::Writer<msg::Experience>> experience_;
  std::unique_ptr<core::dds::Writer<msg::SampleRequest>> requests_;
  std::map<int, std::unique_ptr<core::dds::Reader<msg::SampleReply>>> replies_;
  std::map<int, std::map<std::uint64_t, msg::SampleReply>> got_;
};

std::set<std::uint64_t> ids_of(const std::map<std::uint64_t, msg::SampleReply>& replies) {
  std::set<std::uint64_t> ids;
  for (const auto& [id, r] : replies) ids.insert(id);
  return ids;
}

// The actors whose chunks a queue reply carries, in order.
std::vector<std::uint32_t> actors_of(const msg::SampleReply& r) {
  std::vector<std::uint32_t> actors;
  for (const msg::Experience& c : r.chunks()) actors.push_back(c.index());
  return actors;
}

}  // namespace

TEST(ReplayLearners, ALearnerCountOutsideOneToEightIsRefused) {
  for (int learners : {0, 9, -1}) {
    const std::string run = run_name("count");
    try {
      replay::ReplayService service(replay_options(run, 212, learners, false));
      ADD_FAILURE() << "learners " << learners << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("learners"), std::string::npos) << "the message names the option: " << e.what();
    }
  }
}

TEST(ReplayLearners, EachLearnersRepliesGoOnItsOwnTopicOnly) {
  const std::string run = run_name("topics");
  replay::ReplayService service(replay_options(run, 207, 2, false));
  Peers peers(run, 207);
  peers.listen(0);
  peers.listen(1);
  peers.listen(-1);  // the replies' own topic: no writer of the service is there with 2 learners
  ASSERT_TRUE(peers.matched(service, {-1}));
  ASSERT_TRUE(peers.send(chunk_of(run, 0, 0, false)));
  ASSERT_TRUE(peers.until(service, [&] { return Peers::counter(service, "table_replay.size") >= 8; }, "8 transitions"));

  ASSERT_TRUE(peers.ask(0, 1, "replay", 4));
  ASSERT_TRUE(peers.ask(1, 2, "replay", 4));
  ASSERT_TRUE(peers.ask(2, 3, "replay", 4));  // a learner the run does not have
  ASSERT_TRUE(peers.until(
      service,
      [&] {
        return peers.got(0).count(1) && peers.got(1).count(2) &&
               Peers::counter(service, "rejected_request_unknown_learner") == 1;
      },
      "each learner's reply and the refusal"));
  // Each topic's writer delivers in order: a reply of the other learner written on it before
  // these would be here by the time these are.
  ASSERT_TRUE(peers.ask(0, 4, "replay", 4));
  ASSERT_TRUE(peers.ask(1, 5, "replay", 4));
  ASSERT_TRUE(peers.until(service, [&] { return peers.got(0).count(4) && peers.got(1).count(5); }, "the second replies"));

  EXPECT_EQ(ids_of(peers.got(0)), (std::set<std::uint64_t>{1, 4})) << "learner 0's topic carries its replies only";
  EXPECT_EQ(ids_of(peers.got(1)), (std::set<std::uint64_t>{2, 5})) << "learner 1's topic carries its replies only";
  for (int k : {0, 1}) {
    for (const auto& [id, r] : peers.got(k)) {
      EXPECT_EQ(r.learner_index(), static_cast<std::uint32_t>(k)) << "request " << id;
      EXPECT_EQ(r.keys().size(), 4u) << "request " << id;
    }
  }
  EXPECT_TRUE(peers.got(-1).empty()) << "nothing on the replies' own topic";
  EXPECT_EQ(peers.reader(-1).matched(), 0) << "no writer of the service on the replies' own topic";
  EXPECT_EQ(Peers::counter(service, "requests_served"), 4);
  EXPECT_EQ(Peers::counter(service, "learner.0.requests_served"), 2);
  EXPECT_EQ(Peers::counter(service, "learner.1.requests_served"), 2);
  EXPECT_EQ(Peers::counter(service, "requests_waiting"), 0);
}

TEST(ReplayLearners, ALearnerNotMatchedYetHoldsBackOnlyItsOwnRequests) {
  const std::string run = run_name("unmatched");
  replay::ReplayService service(replay_options(run, 208, 2, false));
  Peers peers(run, 208);
  peers.listen(0);  // learner 1's reader comes later
  ASSERT_TRUE(peers.matched(service));
  ASSERT_TRUE(peers.send(chunk_of(run, 0, 0, false)));
  ASSERT_TRUE(peers.until(service, [&] { return Peers::counter(service, "table_replay.size") >= 8; }, "8 transitions"));

  // Learner 1 asks first; its reader is not there, so its reply waits. Learner 0's does not.
  ASSERT_TRUE(peers.ask(1, 1, "replay", 4));
  ASSERT_TRUE(peers.until(service, [&] { return Peers::counter(service, "learner.1.requests_waiting") == 1; },
                          "learner 1's request to wait"));
  ASSERT_TRUE(peers.ask(0, 2, "replay", 4));
  ASSERT_TRUE(peers.until(service, [&] { return peers.got(0).count(2) > 0; }, "learner 0's reply"));
  EXPECT_EQ(Peers::counter(service, "learner.1.requests_waiting"), 1);
  EXPECT_EQ(Peers::counter(service, "learner.1.matched"), 0);
  EXPECT_EQ(Peers::counter(service, "learner.0.matched"), 1);
  EXPECT_EQ(Peers::counter(service, "learner.1.requests_served"), 0);

  // Its reader appears: the reply it waited for goes out.
  peers.listen(1);
  ASSERT_TRUE(peers.until(service, [&] { return peers.got(1).count(1) > 0; }, "learner 1's reply once it listens"));
  EXPECT_EQ(Peers::counter(service, "requests_waiting"), 0);
  EXPECT_EQ(ids_of(peers.got(0)), std::set<std::uint64_t>{2});
}

TEST(ReplayLearners, OnPolicyALearnerGetsItsOwnActorsRolloutsAndWaitsAlone) {
  const std::string run = run_name("queue");
  replay::ReplayService service(replay_options(run, 209, 2, true));
  Peers peers(run, 209);
  peers.listen(0);
  peers.listen(1);
  ASSERT_TRUE(peers.matched(service));

  // Learner 0 polls the empty queue.
  ASSERT_TRUE(peers.ask(0, 1, "queue", 2));
  ASSERT_TRUE(peers.until(service, [&] { return Peers::counter(service, "learner.0.requests_waiting") == 1; },
                          "learner 0's long poll"));
  // Rollouts of actors 1 and 3 (learner 1's): learner 0 keeps waiting, learner 1 gets them.
  ASSERT_TRUE(peers.send(chunk_of(run, 1, 0, true)));
  ASSERT_TRUE(peers.send(chunk_of(run, 3, 0, true)));
  ASSERT_TRUE(peers.until(service, [&] { return Peers::counter(service, "learner.1.queue") == 2; }, "two chunks for learner 1"));
  EXPECT_EQ(Peers::counter(service, "learner.0.queue"), 0);
  EXPECT_EQ(Peers::counter(service, "learner.0.requests_waiting"), 1) << "learner 1's chunks are not learner 0's";
  ASSERT_TRUE(peers.ask(1, 2, "queue", 2));
  ASSERT_TRUE(peers.until(service, [&] { return peers.got(1).count(2) > 0; },
                          "learner 1's reply while learner 0's request waits"));
  EXPECT_EQ(actors_of(peers.got(1).at(2)), (std::vector<std::uint32_t>{1, 3}));
  EXPECT_EQ(peers.got(1).at(2).table_size(), 0) << "learner 1's queue is empty now";
  EXPECT_TRUE(peers.got(0).empty());
  EXPECT_EQ(Peers::counter(service, "learner.0.requests_waiting"), 1);

  // Actors 0 and 2 (learner 0's): its waiting request is answered with them.
  ASSERT_TRUE(peers.send(chunk_of(run, 0, 0, true)));
  ASSERT_TRUE(peers.send(chunk_of(run, 2, 0, true)));
  ASSERT_TRUE(peers.until(service, [&] { return peers.got(0).count(1) > 0; }, "learner 0's reply"));
  EXPECT_EQ(actors_of(peers.got(0).at(1)), (std::vector<std::uint32_t>{0, 2}));

  // Each queue holds its own actors' chunks, oldest first; a reply's table_size is what its
  // learner's queue has left.
  ASSERT_TRUE(peers.send(chunk_of(run, 1, 1, true)));
  ASSERT_TRUE(peers.send(chunk_of(run, 0, 1, true)));
  ASSERT_TRUE(peers.send(chunk_of(run, 3, 1, true)));
  ASSERT_TRUE(peers.until(service, [&] { return Peers::counter(service, "chunks") == 7; }, "seven chunks"));
  EXPECT_EQ(Peers::counter(service, "learner.0.queue"), 1);
  EXPECT_EQ(Peers::counter(service, "learner.1.queue"), 2);
  EXPECT_EQ(Peers::counter(service, "size"), 3) << "the size is the queues' together";
  ASSERT_TRUE(peers.ask(1, 3, "queue", 1));
  ASSERT_TRUE(peers.until(service, [&] { return peers.got(1).count(3) > 0; }, "learner 1's second reply"));
  EXPECT_EQ(actors_of(peers.got(1).at(3)), std::vector<std::uint32_t>{1});
  EXPECT_EQ(peers.got(1).at(3).table_size(), 1);
  EXPECT_EQ(Peers::counter(service, "learner.0.queue"), 1);
  EXPECT_EQ(Peers::counter(service, "learner.0.requests_served"), 1);
  EXPECT_EQ(Peers::counter(service, "learner.1.requests_served"), 2);
}

TEST(ReplayLearners, OneLearnerIsAnsweredOnTheRepliesOwnTopicWhateverItsIndex) {
  const std::string run = run_name("one");
  replay::ReplayService service(replay_options(run, 210, 1, false));
  Peers peers(run, 210);
  peers.listen(-1);
  peers.listen(0);  // a learner's own topic: the service has no writer there
  ASSERT_TRUE(peers.matched(service, {0}));
  ASSERT_TRUE(peers.send(chunk_of(run, 0, 0, false)));
  ASSERT_TRUE(peers.until(service, [&] { return Peers::counter(service, "table_replay.size") >= 8; }, "8 transitions"));
  ASSERT_TRUE(peers.ask(0, 1, "replay", 4));
  ASSERT_TRUE(peers.ask(5, 2, "replay", 4));
  ASSERT_TRUE(peers.until(service, [&] { return peers.got(-1).size() == 2; }, "both replies"));
  EXPECT_EQ(peers.got(-1).at(2).learner_index(), 5u);
  EXPECT_EQ(Peers::counter(service, "requests_served"), 2);
  EXPECT_EQ(Peers::counter(service, "rejected"), 0);
  EXPECT_EQ(peers.reader(0).matched(), 0);
  EXPECT_TRUE(peers.got(0).empty());
  for (const core::Metric& m : Peers::counters(service)) {
    EXPECT_NE(m.name.rfind("learner.", 0), 0u) << "no per-learner counters for one learner: " << m.name;
  }
}

TEST(ReplayLearners, QueuedRolloutsSurviveASnapshotRestoredUnderAnotherLearnerCount) {
  const std::string run = run_name("snapshot");
  const std::string folder = testing::TempDir() + "/" + run + "-snapshots";
  std::filesystem::remove_all(folder);
  struct Cleanup {
    std::string folder;
    ~Cleanup() { std::filesystem::remove_all(folder); }
  } cleanup{folder};

  {  // Two learners queue actors 0..3's rollouts (0 and 2 for learner 0) and snapshot them.
    replay::ReplayService service(replay_options(run, 211, 2, true, folder));
    Peers peers(run, 211);
    ASSERT_TRUE(peers.matched(service));
    for (std::uint32_t actor : {0u, 1u, 2u, 3u}) ASSERT_TRUE(peers.send(chunk_of(run, actor, 0, true)));
    ASSERT_TRUE(peers.until(service, [&] { return Peers::counter(service, "chunks") == 4; }, "four chunks"));
    EXPECT_EQ(Peers::counter(service, "learner.0.queue"), 2);
    EXPECT_EQ(Peers::counter(service, "learner.1.queue"), 2);
    service.finish();  // the snapshot on the way out
    ASSERT_EQ(Peers::counter(service, "snapshot.count"), 1) << Peers::dump(service);
  }
  {  // One learner: all four, in the order they came.
    replay::ReplayService service(replay_options(run, 211, 1, true, folder));
    ASSERT_EQ(Peers::counter(service, "restored"), 1) << Peers::dump(service);
    EXPECT_EQ(Peers::counter(service, "size"), 4);
    service.finish();  // a snapshot of one learner's queue, for the next restore
    ASSERT_EQ(Peers::counter(service, "snapshot.count"), 1) << Peers::dump(service);
    Peers peers(run, 211);
    peers.listen(-1);
    ASSERT_TRUE(peers.matched(service));
    ASSERT_TRUE(peers.ask(0, 1, "queue", 4));
    ASSERT_TRUE(peers.until(service, [&] { return peers.got(-1).count(1) > 0; }, "the restored chunks"));
    EXPECT_EQ(actors_of(peers.got(-1).at(1)), (std::vector<std::uint32_t>{0, 1, 2, 3}));
  }
  {  // Two learners again, from one learner's snapshot: each chunk back to its actor's learner.
    replay::ReplayService service(replay_options(run, 211, 2, true, folder));
    ASSERT_EQ(Peers::counter(service, "restored"), 1) << Peers::dump(service);
    EXPECT_EQ(Peers::counter(service, "learner.0.queue"), 2);
    EXPECT_EQ(Peers::counter(service, "learner.1.queue"), 2);
    Peers peers(run, 211);
    peers.listen(0);
    peers.listen(1);
    ASSERT_TRUE(peers.matched(service));
    ASSERT_TRUE(peers.ask(1, 1, "queue", 4));
    ASSERT_TRUE(peers.ask(0, 2, "queue", 4));
    ASSERT_TRUE(peers.until(service, [&] { return peers.got(0).count(2) && peers.got(1).count(1); }, "both learners' chunks"));
    EXPECT_EQ(actors_of(peers.got(0).at(2)), (std::vector<std::uint32_t>{0, 2}));
    EXPECT_EQ(actors_of(peers.got(1).at(1)), (std::vector<std::uint32_t>{1, 3}));
  }
}
