// Tests of tools/sim/sweep.cc and `paplan sim --exposure-sweep`: the list parser, the folder
// names, and a tiny sweep through the CLI (its three files, their rows, each exposure's own
// outputs), and bad lists rejected with exit 2 before anything is written.
#include "sim/sweep.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "testing/run_command.h"

namespace paplan::sim {
namespace {

using nlohmann::json;

TEST(SimSweep, ParsesACommaSeparatedListOfMilliseconds) {
  auto l = ParseExposureList("0.05,0.5, 2 ,8,20");
  ASSERT_TRUE(l.ok()) << l.status().message();
  EXPECT_EQ(*l, (std::vector<double>{0.05, 0.5, 2.0, 8.0, 20.0}));
  auto one = ParseExposureList("1e1");
  ASSERT_TRUE(one.ok());
  EXPECT_EQ(*one, std::vector<double>{10.0});
}

TEST(SimSweep, RejectsEmptyNonNumericNonPositiveAndRepeatedExposures) {
  for (const char* bad : {"", " ", "abc", "2,x", "2ms", "0.5,,2", "2,", "0", "-1", "1,-0.5", "inf", "nan", "1e999",
                          "2,2"}) {
    auto l = ParseExposureList(bad);
    EXPECT_FALSE(l.ok()) << "\"" << bad << "\"";
    if (!l.ok()) {
      EXPECT_FALSE(l.status().message().empty());
    }
  }
}

TEST(SimSweep, FolderNamesAreTheShortestDecimalOfTheExposure) {
  EXPECT_EQ(ExposureDirName(0.05), "exp_0.05");
  EXPECT_EQ(ExposureDirName(20.0), "exp_20");
  EXPECT_EQ(ExposureDirName(0.1 + 0.2), "exp_0.30000000000000004");  // distinct from 0.3
  EXPECT_EQ(ExposureDirName(0.3), "exp_0.3");
}

class SimSweepCommand : public ::testing::Test {
 protected:
  testing::CommandResult Sim(const std::string& args) {
    return testing::RunCommand(std::string(PAPLAN_BINARY) + " sim " + args, dir_.path());
  }
  testing::TempDir dir_;
};

int CountLinesStartingWith(const std::string& text, const std::string& prefix) {
  std::istringstream in(text);
  int n = 0;
  for (std::string line; std::getline(in, line);) n += line.rfind(prefix, 0) == 0 ? 1 : 0;
  return n;
}

TEST_F(SimSweepCommand, ATinySweepWritesTheJsonTheTableAndThePlotWithARowPerExposureAndPlanner) {
  const auto out = dir_.path() / "sweep";
  const auto r = Sim("--world plane --compare --exposure-sweep 0.5,20 --runs 1 --seed 2 --candidates 100 "
                     "--max-duration-s 2 --out '" + out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("exposure 1/2 (0.5 ms)"), std::string::npos) << r.err;  // progress on stderr
  EXPECT_NE(r.err.find("exposure 2/2 (20 ms)"), std::string::npos) << r.err;

  const json doc = json::parse(testing::ReadFile(out / "sweep.json"));
  EXPECT_EQ(json::parse(r.out), doc);  // stdout is the same document
  EXPECT_EQ(doc["world"], "plane");
  EXPECT_EQ(doc["runs"], 1);
  EXPECT_EQ(doc["planners"], json({"agnostic", "aware"}));
  EXPECT_EQ(doc["exposures_ms"], json({0.5, 20.0}));
  ASSERT_EQ(doc["sweep"].size(), 2u);
  const char* dirs[] = {"exp_0.5", "exp_20"};
  for (int i = 0; i < 2; ++i) {
    const json& pt = doc["sweep"][i];
    EXPECT_EQ(pt["dir"], dirs[i]);
    // Each exposure's own outputs, flown at that exposure, with the summaries the sweep quotes.
    const json metrics = json::parse(testing::ReadFile(out / dirs[i] / "metrics.json"));
    for (const char* planner : {"agnostic", "aware"}) {
      EXPECT_EQ(pt["summary"][planner]["runs"], 1) << planner;
      EXPECT_EQ(pt["summary"][planner], metrics["summary"][planner]) << dirs[i] << " " << planner;
    }
    for (const json& p : metrics["planners"]) EXPECT_DOUBLE_EQ(p["exposure_ms"].get<double>(), pt["exposure_ms"].get<double>());
    for (const char* f : {"report.md", "top_down.png", "angular_velocity.png"})
      EXPECT_TRUE(std::filesystem::exists(out / dirs[i] / f)) << dirs[i] << "/" << f;
  }

  const std::string md = testing::ReadFile(out / "sweep.md");
  EXPECT_NE(md.find("| exposure [ms] | planner | angular velocity [rad/s] | speed [m/s] | features in FOV | pos. std [m] | VIO failures"),
            std::string::npos)
      << md;
  EXPECT_EQ(CountLinesStartingWith(md, "| [0.5](exp_0.5/report.md) | agnostic |"), 1) << md;
  EXPECT_EQ(CountLinesStartingWith(md, "| [0.5](exp_0.5/report.md) | aware |"), 1) << md;
  EXPECT_EQ(CountLinesStartingWith(md, "| [20](exp_20/report.md) | agnostic |"), 1) << md;
  EXPECT_EQ(CountLinesStartingWith(md, "| [20](exp_20/report.md) | aware |"), 1) << md;
  EXPECT_EQ(CountLinesStartingWith(md, "| ["), 4) << md;

  const cv::Mat png = cv::imread((out / "sweep.png").string());
  ASSERT_FALSE(png.empty());
  EXPECT_EQ(png.cols, 960);
  EXPECT_EQ(png.rows, 2 * 520);  // angular velocity above speed
}

TEST_F(SimSweepCommand, OnePlannerSweepsToo) {
  const auto out = dir_.path() / "one";
  const auto r = Sim("--world plane --planner agnostic --exposure-sweep 8 --runs 1 --candidates 100 "
                     "--max-duration-s 1 --out '" + out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json doc = json::parse(testing::ReadFile(out / "sweep.json"));
  EXPECT_EQ(doc["planners"], json({"agnostic"}));
  ASSERT_EQ(doc["sweep"].size(), 1u);
  EXPECT_EQ(doc["sweep"][0]["summary"].size(), 1u);
  EXPECT_TRUE(std::filesystem::exists(out / "exp_8" / "metrics.json"));
  EXPECT_TRUE(std::filesystem::exists(out / "sweep.png"));
}

TEST_F(SimSweepCommand, BadListsExitTwoWithOneLineNamingTheFlagAndWriteNothing) {
  const auto out = dir_.path() / "never";
  for (const std::string bad : {"''", "abc", "0.5,x", "0", "-2", "0.5,,2", "3,3", "--exposure-ms 8 --exposure-sweep 0.5,2"}) {
    const std::string args = bad.rfind("--", 0) == 0 ? bad : "--exposure-sweep " + bad;
    const auto r = Sim("--world plane --runs 1 --candidates 50 --max-duration-s 1 " + args + " --out '" + out.string() + "'");
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.err;
    EXPECT_NE(r.err.find("--exposure-sweep"), std::string::npos) << args << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << args;
    EXPECT_FALSE(std::filesystem::exists(out)) << args;
  }
}

}  // namespace
}  // namespace paplan::sim
