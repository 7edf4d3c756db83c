// A process that publishes malformed experience (wrong sizes, NaN, another run's name, an
// action outside the space, statistics that would outweigh the run's) into a real `ddsrl replay` process: the service does not crash,
// counts each chunk as rejected with its reason, and still accepts the valid one.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <thread>

#include "core/dds/participant.hpp"
#include "core/dds/wire.hpp"
#include "launcher/fleet_status.hpp"
#include "replay_process.hpp"

using namespace ddsrl;
using core::dds::Clock;

using testing_fleet::cartpole_chunk;

TEST(MalformedExperience, IsRejectedAndCountedWithoutCrashingTheReplay) {
  const std::string run = "malformed-" + std::to_string(getpid());
  const int domain = 30 + static_cast<int>(getpid() % 10);  // 30-39: no other test uses them (tests/CMakeLists.txt)
  const std::string log = testing::TempDir() + "/" + run + "-replay.log";
  testing_fleet::ReplayProcess process("cartpole_dqn.yaml", run, domain, log);
  launcher::ChildProcess& replay = process.child();

  core::dds::Participant me({DDSRL_SOURCE_DIR "/deploy/qos/default.xml", domain, run, "malformed-publisher"});
  core::dds::Signal signal;
  auto writer = me.writer<msg::Experience>(core::dds::profile::kExperienceWriter);
  auto status = me.reader<msg::Status>(core::dds::profile::kStatusReader, &signal);
  ASSERT_TRUE(writer->wait_for_matched(1, Clock::now() + std::chrono::seconds(30))) << "the replay never appeared";
  process.note_files();

  std::vector<msg::Experience> bad;
  bad.push_back(cartpole_chunk(run, 0, 8));
  bad.back().obs().resize(5);  // wrong sizes: obs of 5 floats for 8 steps
  bad.push_back(cartpole_chunk(run, 1, 8));
  bad.back().reward()[3] = std::nanf("");  // NaN
  bad.push_back(cartpole_chunk(run, 2, 8));
  bad.back().next_obs()[0] = INFINITY;
  bad.push_back(cartpole_chunk("someone-elses-run", 3, 8));  // another run's name
  bad.push_back(cartpole_chunk(run, 4, 8));
  bad.back().action()[0] = 7.0f;  // CartPole has 2 actions
  bad.push_back(cartpole_chunk(run, 5, 0));  // empty
  bad.push_back(cartpole_chunk(run, 6, 8));
  bad.back().env_index()[2] = 9;  // an env the actor does not have
  bad.push_back(cartpole_chunk(run, 7, 8));
  bad.back().obs_dim(3);
  bad.push_back(cartpole_chunk(run, 8, 8));
  bad.back().obs_count(1e9);  // moments outweighing every other sender's
  bad.back().obs_mean({0, 0, 0, 0});
  bad.back().obs_var({1, 1, 1, 1});
  for (const msg::Experience& c : bad) ASSERT_TRUE(writer->write(c, Clock::now() + std::chrono::seconds(10)));
  ASSERT_TRUE(writer->write(cartpole_chunk(run, 9, 8), Clock::now() + std::chrono::seconds(10)));

  nlohmann::json counters;
  const auto deadline = Clock::now() + std::chrono::seconds(30);
  std::uint64_t seen = 0;
  bool done = false;
  while (!done && Clock::now() < deadline) {
    msg::Status s;
    while (status->take(s)) {
      if (s.role() != "replay") continue;
      counters = launcher::counters_json(core::dds::wire::counters_of(s));
      done = counters.value("rejected", 0) + counters.value("chunks", 0) >= 10;
    }
    ASSERT_FALSE(replay.poll()) << "the replay died: " << replay.describe_exit();
    signal.wait_until(seen, std::min(deadline, Clock::now() + std::chrono::milliseconds(100)));
  }
  ASSERT_TRUE(done) << "the replay did not account for every chunk: " << counters.dump();
  EXPECT_EQ(counters.value("chunks", 0), 1) << counters.dump();
  EXPECT_EQ(counters.value("rejected", 0), 9) << counters.dump();
  EXPECT_EQ(counters.value("rejected_bad_moments", 0), 1) << counters.dump();
  EXPECT_EQ(counters.value("rejected_wrong_sizes", 0), 4) << counters.dump();
  EXPECT_EQ(counters.value("rejected_non_finite", 0), 2) << counters.dump();
  EXPECT_EQ(counters.value("rejected_wrong_run", 0), 1) << counters.dump();
  EXPECT_EQ(counters.value("rejected_bad_action", 0), 1) << counters.dump();
  EXPECT_FALSE(replay.poll()) << "the replay is still serving";

  // And it stops cleanly when asked.
  replay.signal(SIGTERM);
  const auto stop_deadline = Clock::now() + std::chrono::seconds(10);
  while (!replay.poll() && Clock::now() < stop_deadline) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_TRUE(replay.poll());
  EXPECT_TRUE(WIFEXITED(*replay.exit_status()) && WEXITSTATUS(*replay.exit_status()) == 0) << replay.describe_exit();
}
