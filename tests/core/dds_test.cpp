// core/dds against real Fast DDS participants in this process: profiles load or fail with
// the file and profile named, samples cross between participants of one run, and runs are
// isolated by partition. Each test uses its own domain so the binary's tests can run in
// parallel with every other test.
#include <gtest/gtest.h>
#include <unistd.h>

#include <string>

#include "core/dds/participant.hpp"

using namespace ddsrl::core::dds;

namespace {

std::string qos_file() { return std::string(DDSRL_SOURCE_DIR) + "/deploy/qos/default.xml"; }
// Domains 200..232 belong to unit tests; the pid keeps concurrent runs of this binary apart.
int test_domain(int offset) { return 70 + (static_cast<int>(getpid()) + offset) % 30; }  // 70-99 (tests/CMakeLists.txt)

ParticipantOptions options(const std::string& run, int domain, const std::string& qos = qos_file()) {
  return ParticipantOptions{.qos_file = qos, .domain = domain, .run = run, .name = "dds-test"};
}

}  // namespace

TEST(Dds, ExperienceCrossesBetweenParticipantsOfOneRun) {
  const int domain = test_domain(0);
  const std::string run = "dds-test-" + std::to_string(getpid());
  Participant a(options(run, domain)), b(options(run, domain));
  Signal signal;
  auto writer = a.writer<ddsrl::msg::Experience>(profile::kExperienceWriter);
  auto reader = b.reader<ddsrl::msg::Experience>(profile::kExperienceReader, &signal);
  ASSERT_TRUE(writer->wait_for_matched(1, Clock::now() + std::chrono::seconds(20)));
  for (int i = 0; i < 10; ++i) {
    ddsrl::msg::Experience chunk;
    chunk.run(run);
    chunk.chunk_number(static_cast<unsigned long long>(i));
    chunk.obs(std::vector<float>(1000, static_cast<float>(i)));
    ASSERT_TRUE(writer->write(chunk, Clock::now() + std::chrono::seconds(10)));
  }
  const auto deadline = Clock::now() + std::chrono::seconds(20);
  std::uint64_t seen = 0;
  int received = 0;
  ddsrl::msg::Experience got;
  while (received < 10 && Clock::now() < deadline) {
    while (reader->take(got)) {
      EXPECT_EQ(got.chunk_number(), static_cast<unsigned long long>(received));  // reliable and in order
      EXPECT_EQ(got.obs().size(), 1000u);
      ++received;
    }
    signal.wait_until(seen, std::min(deadline, Clock::now() + std::chrono::milliseconds(100)));
  }
  EXPECT_EQ(received, 10);
}

TEST(Dds, TakeEachTakesABatchInOrderWithItsSendTimes) {
  const int domain = test_domain(4);
  const std::string run = "dds-batch-" + std::to_string(getpid());
  Participant a(options(run, domain)), b(options(run, domain));
  Signal signal;
  auto writer = a.writer<ddsrl::msg::Experience>(profile::kExperienceWriter);
  auto reader = b.reader<ddsrl::msg::Experience>(profile::kExperienceReader, &signal);
  ASSERT_TRUE(writer->wait_for_matched(1, Clock::now() + std::chrono::seconds(20)));
  const auto before = std::chrono::system_clock::now();
  for (int i = 0; i < 12; ++i) {
    ddsrl::msg::Experience chunk;
    chunk.run(run);
    chunk.chunk_number(static_cast<unsigned long long>(i));
    chunk.obs(std::vector<float>(100, static_cast<float>(i)));
    ASSERT_TRUE(writer->write(chunk, Clock::now() + std::chrono::seconds(10)));
  }
  ASSERT_TRUE(writer->wait_for_acknowledgments(Clock::now() + std::chrono::seconds(20)));
  std::vector<ddsrl::msg::Experience> got;
  std::vector<std::size_t> batches;
  const auto deadline = Clock::now() + std::chrono::seconds(20);
  while (got.size() < 12 && Clock::now() < deadline) {
    const std::size_t n = reader->take_each(5, [&](ddsrl::msg::Experience& c, std::chrono::system_clock::time_point sent) {
      EXPECT_GE(sent, before - std::chrono::seconds(1));
      EXPECT_LE(sent, std::chrono::system_clock::now() + std::chrono::seconds(1));
      got.push_back(std::move(c));  // the loan may be moved from
    });
    if (n > 0) batches.push_back(n);
  }
  ASSERT_EQ(got.size(), 12u);
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].chunk_number(), i);  // reliable and in order across batches
    EXPECT_EQ(got[i].obs(), std::vector<float>(100, static_cast<float>(i)));
  }
  // Everything was in the reader before the first take: batches of at most 5, the first full.
  ASSERT_FALSE(batches.empty());
  EXPECT_EQ(batches.front(), 5u);
  for (std::size_t n : batches) EXPECT_LE(n, 5u);
  EXPECT_EQ(reader->take_each(5, [](ddsrl::msg::Experience&, std::chrono::system_clock::time_point) {}), 0u);
  EXPECT_EQ(reader->take_each(0, [](ddsrl::msg::Experience&, std::chrono::system_clock::time_point) {}), 0u);
}

TEST(Dds, RunsInDifferentPartitionsNeverMatch) {
  const int domain = test_domain(1);
  const std::string run = "dds-iso-" + std::to_string(getpid());
  Participant mine(options(run, domain)), other_writer_side(options(run + "-other", domain)),
      my_writer_side(options(run, domain));
  auto reader = mine.reader<ddsrl::msg::Status>(profile::kStatusReader);
  auto foreign = other_writer_side.writer<ddsrl::msg::Status>(profile::kStatusWriter);
  auto own = my_writer_side.writer<ddsrl::msg::Status>(profile::kStatusWriter);
  // Once the run's own writer has matched, discovery has seen every participant; the
  // other run's writer, discovered at the same time, must not have matched.
  ASSERT_TRUE(own->wait_for_matched(1, Clock::now() + std::chrono::seconds(20)));
  ASSERT_TRUE(reader->wait_for_matched(1, Clock::now() + std::chrono::seconds(20)));
  EXPECT_EQ(foreign->matched(), 0);
  EXPECT_EQ(reader->matched(), 1);
}

// (A file that lacks a profile is tested through the command line, in a fresh process:
// Fast DDS's profile registry is process-wide, tests/cli/cli_errors_test.py.)
TEST(Dds, AMissingFileIsAnErrorNamingTheFile) {
  try {
    Participant p(options("x", test_domain(2), "/nonexistent/qos.xml"));
    FAIL() << "no error";
  } catch (const DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/qos.xml"), std::string::npos) << e.what();
  }
}

// `ddsrl top` without --run watches every run of the domain through partition "*"; such a
// participant must not be able to publish into every run at once, and wildcards stay refused
// as run names everywhere else.
TEST(Dds, AnAllRunsObserverReadsEveryRunAndWritesNothing) {
  const int domain = test_domain(3);
  const std::string run = "dds-all-" + std::to_string(getpid());
  ParticipantOptions all = options("", domain);
  all.all_runs = true;
  Participant observer(all), a(options(run + "-a", domain)), b(options(run + "-b", domain));
  auto reader = observer.reader<ddsrl::msg::Status>(profile::kStatusReader);
  auto wa = a.writer<ddsrl::msg::Status>(profile::kStatusWriter);
  auto wb = b.writer<ddsrl::msg::Status>(profile::kStatusWriter);
  EXPECT_TRUE(reader->wait_for_matched(2, Clock::now() + std::chrono::seconds(20))) << reader->matched();
  EXPECT_THROW(observer.writer<ddsrl::msg::Control>(profile::kControlWriter), DdsError);
  ParticipantOptions named = all;
  named.run = run;
  EXPECT_THROW(Participant{named}, DdsError);
  EXPECT_THROW(Participant{options("*", domain)}, DdsError);
  EXPECT_THROW(Participant{options("run?", domain)}, DdsError);
}
