// What a real `ddsrl replay` process does with the requests of a learner that has died: once
// the launcher's Roster names the successor, the dead one's waiting request is dropped, not
// answered with the chunks the successor needs (an on-policy fleet would wait for them: each
// actor sends one chunk per parameter version). The test process plays the dead learner, the
// launcher, an actor and the restarted learner.
#include <gtest/gtest.h>
#include <unistd.h>

#include <functional>
#include <nlohmann/json.hpp>

#include "core/dds/participant.hpp"
#include "core/dds/wire.hpp"
#include "launcher/fleet_status.hpp"
#include "replay_process.hpp"

using namespace ddsrl;
using core::dds::Clock;

TEST(ReplayRequests, ADeadLearnersWaitingRequestGivesWayToItsSuccessor) {
  const std::string run = "requests-" + std::to_string(getpid());
  const int domain = 20 + static_cast<int>(getpid() % 10);  // 20-29: no other test uses them (tests/CMakeLists.txt)
  testing_fleet::ReplayProcess process("cartpole_ppo.yaml", run, domain, testing::TempDir() + "/" + run + "-replay.log");

  namespace profile = core::dds::profile;
  core::dds::Participant me({DDSRL_SOURCE_DIR "/deploy/qos/default.xml", domain, run, "requests-test"});
  core::dds::Signal signal;
  auto experience = me.writer<msg::Experience>(profile::kExperienceWriter);
  auto requests = me.writer<msg::SampleRequest>(profile::kRequestWriter);
  auto roster = me.writer<msg::Roster>(profile::kControlWriter);
  auto replies = me.reader<msg::SampleReply>(profile::kReplyReader, &signal);
  auto status = me.reader<msg::Status>(profile::kStatusReader, &signal);
  const auto matched = Clock::now() + std::chrono::seconds(30);
  ASSERT_TRUE(experience->wait_for_matched(1, matched) && requests->wait_for_matched(1, matched) &&
              replies->wait_for_matched(1, matched))
      << "the replay never appeared";
  process.note_files();

  nlohmann::json counters;
  // The replay's counters once `holds` them (false after 30 s).
  const auto until = [&](const std::function<bool(const nlohmann::json&)>& holds) {
    const auto deadline = Clock::now() + std::chrono::seconds(30);
    std::uint64_t seen = 0;
    while (Clock::now() < deadline) {
      msg::Status s;
      while (status->take(s)) {
        if (s.role() == "replay") counters = launcher::counters_json(core::dds::wire::counters_of(s));
      }
      if (!counters.is_null() && holds(counters)) return true;
      if (process.child().poll()) return false;
      signal.wait_until(seen, std::min(deadline, Clock::now() + std::chrono::milliseconds(100)));
    }
    return false;
  };
  const auto ask = [&](std::uint32_t incarnation, std::uint64_t id) {
    msg::SampleRequest r;
    r.run(run);
    r.role("learner");
    r.index(0);
    r.incarnation(incarnation);
    r.request_id(id);
    r.table("queue");
    r.batch_size(1);
    return requests->write(r, Clock::now() + std::chrono::seconds(10));
  };

  // The learner that is about to die: a long poll on the empty queue.
  ASSERT_TRUE(ask(1, 1));
  ASSERT_TRUE(until([](const nlohmann::json& c) { return c.value("requests_waiting", 0) == 1; })) << counters.dump();

  // The launcher reaps it and names its successor, incarnation 2, before that is even up.
  msg::Roster r;
  r.run(run);
  r.role("launcher");
  r.incarnation(7);
  r.sequence_number(1);
  msg::RosterMember learner;
  learner.role("learner");
  learner.index(0);
  learner.incarnation(2);
  r.members().push_back(learner);
  ASSERT_TRUE(roster->write(r, Clock::now() + std::chrono::seconds(10)));
  ASSERT_TRUE(until([](const nlohmann::json& c) {
    return c.value("requests_waiting", 1) == 0 && c.value("rejected_request_superseded", 0) == 1;
  })) << "the dead learner's request still waits: " << counters.dump();

  // An actor's chunk, then the successor asks: the chunk is its, and nothing went to the dead one.
  ASSERT_TRUE(experience->write(testing_fleet::cartpole_chunk(run, 0, 8, true), Clock::now() + std::chrono::seconds(10)));
  ASSERT_TRUE(until([](const nlohmann::json& c) { return c.value("chunks", 0) == 1; })) << counters.dump();
  ASSERT_TRUE(ask(2, 1));
  const auto deadline = Clock::now() + std::chrono::seconds(30);
  std::uint64_t seen = 0;
  std::vector<std::uint32_t> answered;  // the incarnations replies went to
  std::size_t chunks = 0;
  while (answered.empty() && Clock::now() < deadline) {
    msg::SampleReply reply;
    while (replies->take(reply)) {
      answered.push_back(reply.learner_incarnation());
      chunks += reply.chunks().size();
    }
    signal.wait_until(seen, std::min(deadline, Clock::now() + std::chrono::milliseconds(100)));
  }
  ASSERT_EQ(answered, std::vector<std::uint32_t>{2}) << counters.dump();
  EXPECT_EQ(chunks, 1u);
  EXPECT_FALSE(process.child().poll()) << "the replay is still serving";
}
