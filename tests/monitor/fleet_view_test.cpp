// ddsrl top's model and screen, fed Status messages as a fleet sends them.
#include <gtest/gtest.h>

#include "core/dds/node.hpp"
#include "core/dds/wire.hpp"
#include "monitor/fleet_view.hpp"
#include "monitor/screen.hpp"

namespace ddsrl::monitor {
namespace {

msg::Status status(const std::string& run, const std::string& role, std::uint32_t index, std::uint32_t incarnation,
                   double seconds, std::uint64_t steps, const core::Metrics& counters = {},
                   const std::string& state = "ready") {
  msg::Status s;
  s.run(run);
  s.role(role);
  s.index(index);
  s.incarnation(incarnation);
  s.state(state);
  s.seconds(seconds);
  s.env_steps(steps);
  core::dds::wire::set_counters(counters, s);
  return s;
}

TEST(FleetView, AResumedRunsStepsAreTheLaunchersWhole) {
  // After `launch --resume` the actors count from 0; the launcher's Status has the run's steps.
  FleetView v;
  const auto t = Clock::now();
  v.take(status("r", "actor", 0, 7, 1, 1000), t);
  v.take(status("r", "launcher", 0, 3, 1, 51000), t);
  EXPECT_EQ(v.snapshot(t)[0].env_steps, 51000);
  v.take(status("r", "actor", 0, 7, 2, 60000), t);  // a launcher's heartbeat a moment behind
  EXPECT_EQ(v.snapshot(t)[0].env_steps, 60000);
}

TEST(FleetView, AggregatesARunAndComputesRates) {
  FleetView v;
  const auto t0 = Clock::now();
  for (int k = 0; k <= 4; ++k) {
    const auto t = t0 + std::chrono::milliseconds(500 * k);
    const double sec = 0.5 * k;
    msg::Status a0 = status("r", "actor", 0, 7, sec, 1000 * k);
    msg::Status a1 = status("r", "actor", 1, 8, sec, 500 * k);
    a0.returns({10.0 * k});
    v.take(a0, t);
    v.take(a1, t);
    v.take(status("r", "learner", 0, 9, sec, 0,
                  {{"updates", 10.0 * k}, {"policy_lag", 1}, {"idle_fraction", 0.25}, {"train/value_loss", 0.5},
                   {"consumed_steps", 100.0 * k}}),
           t);
    v.take(status("r", "replay", 0, 10, sec, 0,
                  {{"size", 1234}, {"table_replay.inserts", 300.0 * k}, {"table_replay.samples", 600.0 * k},
                   {"rejected_wrong_size", 2}, {"rejected_wrong_run", 0}}),
           t);
  }
  const auto rows = v.snapshot(t0 + std::chrono::seconds(2));
  ASSERT_EQ(rows.size(), 1u);
  const RunRow& r = rows[0];
  EXPECT_EQ(r.processes, 4);
  EXPECT_EQ(r.ready, 4);
  EXPECT_EQ(r.env_steps, 6000);
  EXPECT_NEAR(r.steps_per_second, 3000, 1e-6);  // 2000 + 1000 per second
  EXPECT_NEAR(r.updates_per_second, 20, 1e-6);
  EXPECT_NEAR(r.inserts_per_second, 600, 1e-6);
  EXPECT_NEAR(r.samples_per_second, 1200, 1e-6) << "the replay's tables, not the learner's consumed steps";
  EXPECT_EQ(r.replay_size, 1234);
  EXPECT_EQ(r.policy_lag, 1);
  EXPECT_EQ(r.idle_fraction, 0.25);
  EXPECT_NEAR(r.return_100, 20, 1e-9);  // 0, 10, 20, 30, 40
  ASSERT_EQ(r.rejected.size(), 1u) << "only reasons with rejections";
  EXPECT_EQ(r.rejected.at("replay wrong_size"), 2);
  ASSERT_EQ(r.losses.size(), 1u);
  EXPECT_EQ(r.losses[0].name, "train/value_loss");
  EXPECT_EQ(r.rows.front().role, "replay") << "replay, learner, then actors";
  EXPECT_EQ(r.state, "running");
}

TEST(FleetView, CountsRestartsSilenceAndStopCauses) {
  FleetView v;
  const auto t0 = Clock::now();
  v.take(status("r", "actor", 0, 1, 5, 100), t0);
  v.take(status("r", "actor", 0, 2, 0.1, 10), t0 + std::chrono::seconds(1));  // restarted
  core::dds::StopCause cause;
  cause.kind = core::dds::StopCause::kControl;
  cause.by = {"r", "control", 0, 4242};
  core::Metrics c;
  cause.add_counters(c);
  v.take(status("r", "learner", 0, 3, 9, 0, c, "stopping"), t0 + std::chrono::seconds(1));
  auto rows = v.snapshot(t0 + std::chrono::seconds(4));
  ASSERT_EQ(rows.size(), 1u);
  const ProcessRow* actor = nullptr;
  const ProcessRow* learner = nullptr;
  for (const ProcessRow& p : rows[0].rows) (p.role == "actor" ? actor : learner) = &p;
  ASSERT_TRUE(actor && learner);
  EXPECT_EQ(actor->restarts, 1);
  EXPECT_EQ(actor->env_steps, 110) << "earlier incarnations' steps are kept";
  EXPECT_EQ(actor->state, "silent");
  EXPECT_EQ(learner->stop, "a stop Control from control-0 (incarnation 4242)");
  EXPECT_EQ(rows[0].state, "stopping");
  EXPECT_EQ(v.snapshot(t0 + std::chrono::seconds(10))[0].state, "ended");
  EXPECT_TRUE(v.snapshot(t0 + std::chrono::seconds(200)).empty()) << "forgotten after 120 s of silence";
}

TEST(FleetView, AFloodOfStrangersIsBounded) {
  FleetView v;
  const auto t = Clock::now();
  for (std::size_t r = 0; r < FleetView::kMaxRuns + 50; ++r) v.take(status("run" + std::to_string(r), "actor", 0, 1, 1, 1), t);
  for (std::uint32_t i = 0; i < FleetView::kMaxProcesses + 50; ++i) v.take(status("run0", "actor", i, 1, 1, 1), t);
  // A sender whose clock stands still would otherwise grow its 5 s history for ever.
  for (int k = 0; k < 10000; ++k) v.take(status("run1", "actor", 0, 1, 1, 1), t);
  const std::vector<RunRow> rows = v.snapshot(t);
  ASSERT_EQ(rows.size(), FleetView::kMaxRuns);
  EXPECT_EQ(rows[0].run, "run0");
  EXPECT_EQ(rows[0].rows.size(), FleetView::kMaxProcesses);
  // The first ones are still there, the late ones were ignored.
  EXPECT_EQ(rows[0].rows.front().index, 0u);
}

TEST(Screen, SortsSelectsAndFitsTheWidth) {
  std::vector<RunRow> runs(3);
  runs[0].run = "slow", runs[0].steps_per_second = 10;
  runs[1].run = "fast", runs[1].steps_per_second = 1000;
  runs[2].run = "unknown", runs[2].steps_per_second = NAN;
  ScreenState st;
  st.width = 100;
  {
    // Heard first, alone: selected; then a faster run shows up and takes the selection, as
    // nobody chose.
    std::vector<RunRow> first{runs[0]};
    sort_runs(first, st);
    EXPECT_EQ(st.selected, "slow");
  }
  sort_runs(runs, st);
  EXPECT_EQ(runs[0].run, "fast");
  EXPECT_EQ(runs[2].run, "unknown") << "unknown values last";
  EXPECT_EQ(st.selected, "fast") << "the first row, until a person moves the selection";
  move_selection(runs, st, 1);
  EXPECT_EQ(st.selected, "slow");
  move_selection(runs, st, 5);
  EXPECT_EQ(st.selected, "unknown");
  st.descending = false;
  sort_runs(runs, st);
  EXPECT_EQ(runs[0].run, "slow");
  st.sort = SortKey::kRun;
  sort_runs(runs, st);
  EXPECT_EQ(runs[0].run, "fast");
  const std::string text = plain_text(runs, st);
  EXPECT_NE(text.find("run unknown:"), std::string::npos) << text;
  // The keys are the screen's: --once's text has no line of them, a screen has one.
  EXPECT_EQ(text.find("keys:"), std::string::npos) << text;
  bool screen_has_keys = false;
  for (const std::string& line : render(runs, st)) screen_has_keys |= line.find("keys:") != std::string::npos;
  EXPECT_TRUE(screen_has_keys);
  for (const std::string& line : render(runs, st)) {
    std::string visible;
    for (std::size_t i = 0; i < line.size(); ++i) {
      if (line[i] == '\033') {
        while (i < line.size() && line[i] != 'm') ++i;
        continue;
      }
      visible += line[i];
    }
    EXPECT_LE(visible.size(), 100u) << visible;
  }
}

TEST(StopCause, CountersRoundTripAndStrangeNamesAreIgnored) {
  core::dds::StopCause signal;
  signal.kind = core::dds::StopCause::kSignal;
  signal.signal = 15;
  core::Metrics c;
  signal.add_counters(c);
  auto back = core::dds::StopCause::from_counters(c);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->describe(), "signal 15 (SIGTERM)");
  EXPECT_FALSE(core::dds::StopCause::from_counters({{"stop.from..index", 1}, {"stop.fromx", 2}, {"updates", 3}}));
}

}  // namespace
}  // namespace ddsrl::monitor
