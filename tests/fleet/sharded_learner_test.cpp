// A real `ddsrl learner` with two replay shards (fleet.replay_shards: 2), the test process
// playing both shards: every batch is asked of both at once, split by the sizes they report;
// it trains only when both parts came; a part of the wrong size gives the batch up (and a new
// one is asked for), a reply of a shard the run has not, another shard's answer to a request
// and a repeated reply are refused and counted, and nothing of theirs is trained on.
#include <gtest/gtest.h>
#include <unistd.h>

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
  const int domain = 125 + static_cast<int>((getpid() + 11) % 25);  // domains no ctest entry names
  testing_fleet::RoleProcess learner("learner", "cartpole_dqn.yaml", run, domain,
                                     testing::TempDir() + "/" + run + "-learner.log",
                                     {"--set", "fleet.replay_shards=2", "--set", "fleet.actors=2", "--incarnation", "7"});

  namespace profile = core::dds::profile;
  core::dds::Participant me({DDSRL_SOURCE_DIR "/deploy/qos/default.xml", domain, run, "shards-test"});
  core::dds::Signal signal;
  std::vector<std::unique_ptr<core::dds::Reader<msg::SampleRequest>>> requests;
  std::vector<std::unique_ptr<core::dds::Writer<msg::SampleReply>>> replies;  // one per shard, as two replays have
  for (int r = 0; r < 2; ++r) {
    requests.push_back(me.reader<msg::SampleRequest>(profile::kRequestReader, &signal, r));
    replies.push_back(me.writer<msg::SampleReply>(profile::kReplyWriter));
  }
  auto status = me.reader<msg::Status>(profile::kStatusReader, &signal);
  const auto matched = Clock::now() + std::chrono::seconds(30);
  ASSERT_TRUE(requests[0]->wait_for_matched(1, matched) && requests[1]->wait_for_matched(1, matched) &&
              replies[0]->wait_for_matched(1, matched) && replies[1]->wait_for_matched(1, matched))
      << "the learner never appeared";
  learner.note_files();

  // Requests by shard and id, as they come.
  std::map<std::uint64_t, std::pair<std::uint32_t, msg::SampleRequest>> asked;
  nlohmann::json counters;
  std::uint64_t seen = 0;
  const auto poll = [&] {
    for (std::uint32_t r = 0; r < 2; ++r) {
      msg::SampleRequest q;
      while (requests[r]->take(q)) asked[q.request_id()] = {r, q};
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

  // Hostile and careless replies; none of them is trained on.
  send(0, reply_to(run, 5, asked.at(ids[2]).second, 32, 300));  // a shard the run does not have
  send(0, reply_to(run, 0, asked.at(ids[3]).second, 32, 300));  // shard 0 answering shard 1's request
  send(1, reply_to(run, 1, asked.at(ids[1]).second, 32, 100));  // batch 1's part again
  send(0, reply_to(run, 0, asked.at(ids[2]).second, 32, 300));  // batch 2: a good part ...
  send(1, reply_to(run, 1, asked.at(ids[3]).second, 31, 100));  // ... and one short of its portion
  ASSERT_TRUE(until(
      [&] {
        return counter("rejected_not_the_runs_replay") == 1 && counter("rejected_reply_wrong_shard") == 1 &&
               counter("rejected_unrequested_reply") == 1 && counter("rejected_reply_wrong_batch") == 1;
      },
      "each refusal counted once"));
  EXPECT_EQ(counter("updates"), 1) << "nothing refused was trained on";
  // Batch 3, parts in the other order: the second update.
  send(1, reply_to(run, 1, asked.at(ids[5]).second, 32, 100));
  send(0, reply_to(run, 0, asked.at(ids[4]).second, 32, 300));
  ASSERT_TRUE(until([&] { return counter("updates") >= 2; }, "the second update"));
  EXPECT_FALSE(learner.child().poll()) << "the learner is still running";
}
