// A real `ddsrl learner` with two replay shards (fleet.replay_shards: 2, prioritized replay),
// the test process playing both shards: every batch is asked of both at once, split by the
// sizes they report; it trains only when both parts came and sends each shard the priorities
// of its own keys; a part of the wrong size gives the batch up (and a new one is asked for), a
// reply of a shard the run has not, another shard's answer to a request, a repeated reply and
// a table larger than a shard can hold are refused and counted, and nothing of theirs is
// trained on; a shard that restarts is asked again for its own parts only, and a late answer
// to a part asked twice completes the batch.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>

#include "core/dds/participant.hpp"
#include "core/dds/wire.hpp"
#include "launcher/fleet_status.hpp"
#include "replay_process.hpp"

using namespace ddsrl;
using core::dds::Clock;

namespace {

// A reply of `shard` to `request` with `n` CartPole transitions from a table of `size`.
msg::SampleReply reply_to(const std::string& run, std::uint32_t shard, const msg::SampleRequest& request, std::uint32_t n,
                          long long size) {
  msg::SampleReply out;
  out.run(run);
  out.role("replay");
  out.index(shard);
  out.incarnation(100 + shard);
  out.request_id(request.request_id());
  out.learner_index(request.index());
  out.learner_incarnation(request.incarnation());
  out.table(request.table());
  out.obs_dim(4);
  out.action_dim(1);
  out.table_size(size);
  for (std::uint32_t j = 0; j < n; ++j) {
    out.keys().push_back(shard * 100000ULL + j);
    out.probabilities().push_back(1.0 / static_cast<double>(size));
    for (int d = 0; d < 4; ++d) {
      out.obs().push_back(0.01f * static_cast<float>(j + d));
      out.next_obs().push_back(0.01f * static_cast<float>(j + d + 1));
    }
    out.action().push_back(static_cast<float>(j % 2));
    out.reward().push_back(1.0f);
    out.discount().push_back(0.99f);
  }
  return out;
}

}  // namespace

TEST(ShardedLearner, GathersEachBatchFromBothShardsAndRefusesWhatDoesNotFit) {
  const std::string run = "shards-" + std::to_string(getpid());
  const int domain = 40 + static_cast<int>(getpid() % 5);  // 40-44: no other test uses them (tests/CMakeLists.txt)
  testing_fleet::RoleProcess learner("learner", "cartpole_dqn.yaml", run, domain,
                                     testing::TempDir() + "/" + run + "-learner.log",
                                     {"--set", "fleet.replay_shards=2", "--set", "fleet.actors=2", "--set", "dqn.sampler=prioritized",
                                      "--incarnation", "7"});

  namespace profile = core::dds::profile;
  core::dds::Participant me({DDSRL_SOURCE_DIR "/deploy/qos/default.xml", domain, run, "shards-test"});
  core::dds::Signal signal;
  std::vector<std::unique_ptr<core::dds::Reader<msg::SampleRequest>>> requests;
  std::vector<std::unique_ptr<core::dds::Reader<msg::Priorities>>> priorities;
  std::vector<std::unique_ptr<core::dds::Writer<msg::SampleReply>>> replies;  // one per shard, as two replays have
  for (int r = 0; r < 2; ++r) {
    requests.push_back(me.reader<msg::SampleRequest>(profile::kRequestReader, &signal, r));
    priorities.push_back(me.reader<msg::Priorities>(profile::kRequestReader, &signal, r));
    replies.push_back(me.writer<msg::SampleReply>(profile::kReplyWriter));
  }
  auto status = me.reader<msg::Status>(profile::kStatusReader, &signal);
  auto progress = me.writer<msg::ReplayProgress>(profile::kStatusWriter);
  const auto matched = Clock::now() + std::chrono::seconds(30);
  ASSERT_TRUE(requests[0]->wait_for_matched(1, matched) && requests[1]->wait_for_matched(1, matched) &&
              replies[0]->wait_for_matched(1, matched) && replies[1]->wait_for_matched(1, matched))
      << "the learner never appeared";
  learner.note_files();

  // Requests by shard and id, as they come.
  std::map<std::uint64_t, std::pair<std::uint32_t, msg::SampleRequest>> asked;
  std::vector<std::vector<msg::Priorities>> sent_back(2);  // priorities each shard got
  nlohmann::json counters;
  std::uint64_t seen = 0;
  const auto poll = [&] {
    for (std::uint32_t r = 0; r < 2; ++r) {
      msg::SampleRequest q;
      while (requests[r]->take(q)) asked[q.request_id()] = {r, q};
      msg::Priorities p;
      while (priorities[r]->take(p)) sent_back[r].push_back(p);
    }
    msg::Status s;
    while (status->take(s)) {
      if (s.role() == "learner") counters = launcher::counters_json(core::dds::wire::counters_of(s));
    }
  };
  const auto until = [&](const std::function<bool()>& holds, const char* what) {
    const auto deadline = Clock::now() + std::chrono::seconds(30);
    while (Clock::now() < deadline) {
      poll();
      if (holds()) return true;
      if (learner.child().poll()) break;
      signal.wait_until(seen, std::min(deadline, Clock::now() + std::chrono::milliseconds(20)));
    }
    ADD_FAILURE() << "waited in vain for " << what << "; learner counters " << counters.dump();
    return false;
  };
  const auto counter = [&](const char* a, const char* b = nullptr) {
    const nlohmann::json& at = b ? counters.value(a, nlohmann::json::object()) : counters;
    const char* name = b ? b : a;
    return at.is_object() && at.contains(name) ? at[name].get<double>() : 0.0;
  };
  const auto send = [&](std::uint32_t writer, const msg::SampleReply& r) {
    ASSERT_TRUE(replies[writer]->write(r, Clock::now() + std::chrono::seconds(5)));
  };

  // The pipeline: `inflight` (4) batches, each a request of 32 to each shard, sent side by side.
  ASSERT_TRUE(until([&] { return asked.size() >= 8; }, "4 batches of 2 parts"));
  std::vector<std::uint64_t> ids;
  for (const auto& [id, a] : asked) ids.push_back(id);
  for (std::size_t i = 0; i < 8; ++i) {
    const auto& [shard, q] = asked.at(ids[i]);
    EXPECT_EQ(shard, i % 2) << "request " << ids[i] << ": parts go out in shard order";
    EXPECT_EQ(q.batch_size(), 32u) << "an equal split before any shard has answered";
  }
  // Batch 1, both parts, the shards holding 300 and 100: one update.
  send(0, reply_to(run, 0, asked.at(ids[0]).second, 32, 300));
  send(1, reply_to(run, 1, asked.at(ids[1]).second, 32, 100));
  ASSERT_TRUE(until([&] { return counter("updates") >= 1; }, "the first update"));
  // In its place a batch split by the sizes: 48 from the shard of 300, 16 from that of 100.
  ASSERT_TRUE(until(
      [&] {
        for (const auto& [id, a] : asked) {
          if (id > ids[7] && a.first == 0 && a.second.batch_size() == 48 && asked.count(id + 1) &&
              asked.at(id + 1).first == 1 && asked.at(id + 1).second.batch_size() == 16) {
            return true;
          }
        }
        return false;
      },
      "a batch split 48 / 16"));
  EXPECT_EQ(counter("shard_size", "0"), 300);
  EXPECT_EQ(counter("shard_size", "1"), 100);
  // Each shard got the new priorities of its own keys (32 each: the parts of batch 1).
  ASSERT_TRUE(until([&] { return !sent_back[0].empty() && !sent_back[1].empty(); }, "priorities to both shards"));
  for (std::uint32_t r = 0; r < 2; ++r) {
    const msg::Priorities& p = sent_back[r].front();
    EXPECT_EQ(p.keys().size(), 32u) << "shard " << r;
    EXPECT_EQ(p.values().size(), 32u) << "shard " << r;
    for (auto k : p.keys()) EXPECT_EQ(k / 100000, r) << "a key of shard " << k / 100000 << " sent to shard " << r;
  }

  // Hostile and careless replies; none of them is trained on.
  const std::uint64_t newest_before = asked.rbegin()->first;
  send(0, reply_to(run, 0, asked.at(ids[6]).second, 32, 1LL << 40));  // more than a shard holds (50k)
  send(0, reply_to(run, 5, asked.at(ids[2]).second, 32, 300));  // a shard the run does not have
  send(0, reply_to(run, 0, asked.at(ids[3]).second, 32, 300));  // shard 0 answering shard 1's request
  send(1, reply_to(run, 1, asked.at(ids[1]).second, 32, 100));  // batch 1's part again
  send(0, reply_to(run, 0, asked.at(ids[2]).second, 32, 300));  // batch 2: a good part ...
  send(1, reply_to(run, 1, asked.at(ids[3]).second, 31, 100));  // ... and one short of its portion
  ASSERT_TRUE(until(
      [&] {
        return counter("rejected_not_the_runs_replay") == 1 && counter("rejected_reply_wrong_shard") == 1 &&
               counter("rejected_unrequested_reply") == 1 && counter("rejected_reply_wrong_batch") == 1 &&
               counter("rejected_reply_bad_table_size") == 1;
      },
      "each refusal counted once"));
  EXPECT_EQ(counter("updates"), 1) << "nothing refused was trained on";
  // Batches 2 and 4 were given up: one new batch in place of each, parts to both shards.
  ASSERT_TRUE(until(
      [&] {
        int parts = 0;
        for (auto a = asked.upper_bound(newest_before); a != asked.end(); ++a) parts += 1;
        return parts >= 4;
      },
      "two new batches in place of those given up"));
  // Shard 1 restarts (a new incarnation on its progress): only its own outstanding parts are
  // asked again, under new request ids; shard 0's stay as they are.
  const auto count = [&](std::uint32_t r) {
    return std::count_if(asked.begin(), asked.end(), [&](const auto& a) { return a.second.first == r; });
  };
  const auto shard0_before = count(0), shard1_before = count(1);
  for (std::uint32_t life : {101u, 201u}) {
    msg::ReplayProgress p;
    p.run(run);
    p.role("replay");
    p.index(1);
    p.incarnation(life);
    p.items(100);
    ASSERT_TRUE(progress->write(p, Clock::now() + std::chrono::seconds(5)));
    // The pipeline's 4 batches (3, the one after batch 1, the two in place of 2 and 4) each
    // have a part outstanding there.
    ASSERT_TRUE(until([&] { return life == 101u || count(1) >= shard1_before + 4; }, "shard 1's 4 parts asked again"));
  }
  EXPECT_EQ(count(0), shard0_before) << "shard 0 was not asked again";
  // Batch 3: shard 1's part answered late, to the request its restart replaced, before shard
  // 0's: the second update; the answer to the new request is then late and dropped.
  send(1, reply_to(run, 1, asked.at(ids[5]).second, 32, 100));
  send(0, reply_to(run, 0, asked.at(ids[4]).second, 32, 300));
  ASSERT_TRUE(until([&] { return counter("updates") >= 2; }, "the second update"));
  EXPECT_EQ(counter("late_replies"), 1) << "the answer to the replaced request";
  // The request that replaced it: the one asked again at shard 1 for 32 (the new batches' parts
  // there are 16).
  const auto replaced = std::find_if(asked.upper_bound(newest_before), asked.end(), [](const auto& a) {
    return a.second.first == 1 && a.second.second.batch_size() == 32;
  });
  ASSERT_NE(replaced, asked.end()) << "batch 3's part was asked again";
  send(1, reply_to(run, 1, replaced->second.second, 32, 100));
  ASSERT_TRUE(until([&] { return counter("late_parts_dropped") == 1; }, "the second answer dropped"));
  EXPECT_EQ(counter("updates"), 2);
  EXPECT_EQ(counter("rejected_unrequested_reply"), 1) << "a late answer is not a refusal";
  EXPECT_FALSE(learner.child().poll()) << "the learner is still running";
}

// A real `ddsrl replay` as shard 1 of 2: it reads its own shard's topic alone, refuses (and
// counts) a chunk of an actor that hashes to the other shard, and says what it holds and which
// shard it is in its ReplayProgress.
TEST(ShardedReplay, TakesItsOwnActorsChunksOnly) {
  const std::string run = "shard-replay-" + std::to_string(getpid());
  const int domain = 45 + static_cast<int>(getpid() % 5);  // 45-49: no other test uses them (tests/CMakeLists.txt)
  testing_fleet::RoleProcess replay("replay", "cartpole_dqn.yaml", run, domain,
                                    testing::TempDir() + "/" + run + "-replay.log",
                                    {"--set", "fleet.replay_shards=2", "--set", "fleet.actors=4", "--index", "1"});
  namespace profile = core::dds::profile;
  core::dds::Participant me({DDSRL_SOURCE_DIR "/deploy/qos/default.xml", domain, run, "shard-replay-test"});
  core::dds::Signal signal;
  auto mine = me.writer<msg::Experience>(profile::kExperienceWriter, 1);
  auto other = me.writer<msg::Experience>(profile::kExperienceWriter, 0);
  auto status = me.reader<msg::Status>(profile::kStatusReader, &signal);
  auto progress = me.reader<msg::ReplayProgress>(profile::kStatusReader, &signal);
  ASSERT_TRUE(mine->wait_for_matched(1, Clock::now() + std::chrono::seconds(30))) << "shard 1 never appeared";
  replay.note_files();
  EXPECT_EQ(other->matched(), 0) << "shard 1 does not read shard 0's topic";

  // Actor 3 hashes to shard 1 (3 mod 2); actor 2 to shard 0.
  msg::Experience ok = testing_fleet::cartpole_chunk(run, 0, 16);
  msg::Experience elsewhere = testing_fleet::cartpole_chunk(run, 0, 16);
  elsewhere.index(2);
  ASSERT_TRUE(mine->write(ok, Clock::now() + std::chrono::seconds(5)));
  ASSERT_TRUE(mine->write(elsewhere, Clock::now() + std::chrono::seconds(5)));

  nlohmann::json counters = nlohmann::json::object();
  std::int64_t items = -1;
  std::uint32_t index = 99;
  const auto deadline = Clock::now() + std::chrono::seconds(30);
  std::uint64_t seen = 0;
  while (Clock::now() < deadline && !(counters.value("rejected_wrong_shard", 0) == 1 && items > 0)) {
    msg::Status s;
    while (status->take(s)) {
      if (s.role() == "replay") counters = launcher::counters_json(core::dds::wire::counters_of(s));
    }
    msg::ReplayProgress p;
    while (progress->take(p)) {
      items = p.items();
      index = p.index();
    }
    ASSERT_FALSE(replay.child().poll()) << "the replay died";
    signal.wait_until(seen, std::min(deadline, Clock::now() + std::chrono::milliseconds(100)));
  }
  EXPECT_EQ(counters.value("rejected_wrong_shard", 0), 1) << counters.dump();
  EXPECT_EQ(counters.value("chunks", 0), 1) << counters.dump();
  EXPECT_EQ(counters["chunks_from"], nlohmann::json({{"3", 1}})) << counters.dump();
  EXPECT_EQ(index, 1u) << "its progress names its shard";
  EXPECT_EQ(items, counters.value("size", -1)) << "and what it holds: " << counters.dump();
  EXPECT_GT(items, 0);
}
