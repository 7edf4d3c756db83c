// The run folder both commands write, the progress line, the logging facade's levels and the
// data folder's preset names.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/data_files.hpp"
#include "core/log.hpp"
#include "experiment/progress_line.hpp"
#include "experiment/run_folder.hpp"

namespace ddsrl::experiment {
namespace {

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(RunFolder, WritesFixedColumnsEmptyCellsForUnknownAndLongFormLearnerMetrics) {
  const auto dir = std::filesystem::temp_directory_path() / ("run_folder_test_" + std::to_string(getpid()));
  {
    RunFolder f(dir, "x.yaml", "env: CartPole-v1\n", RunFolder::Existing::kRefuse);
    MetricsRow row;
    row.seconds = 1.5;
    row.env_steps = 12345678901.0;
    row.mean_return_100 = 20.25;
    f.append_metrics(row);
    f.append_evaluation({2, 100, 3, 475.5, 1.25, 20});
    f.append_learner_metrics(1.5, 100, 7, {{"train/value_loss", 0.125}, {"updates", 7}, {"bad,name/x", 1}});
  }
  EXPECT_EQ(slurp(dir / "metrics.csv"), std::string(kMetricsColumns) + "\n1.5,12345678901,,0,20.25,,,,,,,,,,,\n");
  EXPECT_EQ(slurp(dir / "evaluations.csv"), std::string(kEvaluationColumns) + "\n2,100,3,475.5,1.25,20\n");
  EXPECT_EQ(slurp(dir / "learner_metrics.csv"), std::string(kLearnerColumns) + "\n1.5,100,7,train/value_loss,0.125\n")
      << "only names with '/', none with a comma";
  EXPECT_NE(slurp(dir / "config.yaml").find("env: CartPole-v1"), std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST(RunFolder, ALiveFolderIsHeldUntilItsWriterEnds) {
  const auto dir = std::filesystem::temp_directory_path() / ("ddsrl-run-folder-lock-" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  EXPECT_EQ(RunFolder::holder(dir), "") << "no folder: nobody holds it";
  {
    RunFolder first(dir, "x.yaml", "env: CartPole-v1\n", RunFolder::Existing::kRefuse);
    EXPECT_EQ(RunFolder::holder(dir), "process " + std::to_string(getpid()));
    try {
      RunFolder second(dir, "x.yaml", "env: CartPole-v1\n", RunFolder::Existing::kClear);
      ADD_FAILURE() << "a second writer of a live folder";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("in use by process " + std::to_string(getpid())), std::string::npos) << e.what();
    }
    EXPECT_THROW(RunFolder::reopen(dir), std::runtime_error);
    EXPECT_EQ(RunFolder::holder(dir), "process " + std::to_string(getpid())) << "holder() left the lock as it was";
  }
  EXPECT_EQ(RunFolder::holder(dir), "") << "released with the RunFolder";
  EXPECT_NE(RunFolder::reopen(dir), nullptr) << "and then resumable";
  // A new run in it: refused, or the old run's files cleared first (with the lock taken).
  std::ofstream(dir / "summary.json") << "{}";
  EXPECT_THROW(RunFolder(dir, "x.yaml", "env: CartPole-v1\n", RunFolder::Existing::kRefuse), std::runtime_error);
  EXPECT_TRUE(std::filesystem::exists(dir / "summary.json")) << "a refused run removed nothing";
  { RunFolder replaced(dir, "x.yaml", "env: CartPole-v1\n", RunFolder::Existing::kClear); }
  EXPECT_FALSE(std::filesystem::exists(dir / "summary.json")) << "the old run's files are gone";
  std::filesystem::remove_all(dir);
}

TEST(Rates, ChangePerSecondSinceTheLatestEarlierCall) {
  Rates r;
  EXPECT_TRUE(std::isnan(r.rate("a", 10, 1)));
  EXPECT_DOUBLE_EQ(r.rate("a", 30, 3), 10);
  EXPECT_DOUBLE_EQ(r.rate("a", 40, 3), 15) << "no time passed since the call at 3 s: measured from the one at 1 s";
  EXPECT_TRUE(std::isnan(Rates().rate("b", 1, 1)));
}

TEST(Rates, AFleetsRateIsMeasuredOverHalfASecondAtLeast) {
  Rates r(0.5);
  EXPECT_TRUE(std::isnan(r.rate("a", 0, 1)));
  EXPECT_TRUE(std::isnan(r.rate("a", 100, 1.01))) << "nothing half a second back yet";
  EXPECT_DOUBLE_EQ(r.rate("a", 1000, 2), 1000);
  // The last row just after a regular one: a burst of 3000 over 10 ms is not 300,000/s.
  EXPECT_DOUBLE_EQ(r.rate("a", 4000, 2.01), 4000 / 1.01) << "measured from the call at 1 s";
  EXPECT_DOUBLE_EQ(r.rate("a", 5000, 3), 4000.0) << "measured from the call at 2 s, the latest kept";
}

TEST(ProgressLine, FractionEtaAndWidth) {
  ProgressLine p(100000, 0);
  EXPECT_DOUBLE_EQ(p.fraction(10, 25000), 0.25);
  EXPECT_DOUBLE_EQ(p.eta(10, 25000, 2500), 30);
  const std::string line = p.line(10, 25000, 2500, "return(100) 20.0", 80, true);
  EXPECT_LE(line.size(), 80u);
  EXPECT_EQ(line.rfind("[", 0), 0u) << line;
  EXPECT_NE(line.find(" 25%"), std::string::npos) << line;
  EXPECT_NE(line.find("25,000/100,000 steps"), std::string::npos) << line;
  EXPECT_NE(line.find("ETA 30 s"), std::string::npos) << line;
  ProgressLine clock(0, 60);
  EXPECT_DOUBLE_EQ(clock.fraction(30, 5), 0.5);
  EXPECT_DOUBLE_EQ(clock.eta(30, 5, 0), 30);
  EXPECT_EQ(thousands(-1234567), "-1,234,567");
  EXPECT_EQ(duration(75), "1 min 15 s");
  EXPECT_EQ(duration(4000), "1 h 06 min");
}

TEST(Log, LevelsParseAndFilter) {
  EXPECT_EQ(core::log::parse_level("warn"), core::log::Level::kWarn);
  EXPECT_EQ(core::log::parse_level("warning"), core::log::Level::kWarn);
  EXPECT_FALSE(core::log::parse_level("loud"));
  EXPECT_FALSE(core::log::parse_level(""));
  core::log::set_level(core::log::Level::kError);
  EXPECT_FALSE(core::log::enabled(core::log::Level::kInfo));
  EXPECT_TRUE(core::log::enabled(core::log::Level::kError));
  core::log::set_level(core::log::Level::kOff);
  EXPECT_FALSE(core::log::enabled(core::log::Level::kError));
  core::log::set_level(core::log::Level::kInfo);
}

TEST(DataFiles, PresetNamesResolveAndUnknownOnesStayAsGiven) {
  EXPECT_EQ(core::resolve_config("no_such_preset"), "no_such_preset");
  EXPECT_EQ(core::resolve_config("some/dir/x.yaml"), "some/dir/x.yaml");
  EXPECT_THROW(core::data_file("qos/no_such_file.xml"), std::runtime_error);
}

}  // namespace
}  // namespace ddsrl::experiment
