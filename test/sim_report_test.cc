// Tests of tools/sim/report.cc and tools/sim/figures.cc: metrics.json, report.md, and the
// figures drawn by matplotlib (or a one-line warning without it).
#include "sim/report.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "sim/worlds.h"

namespace paplan::sim {
namespace {

// A synthetic result: n runs with given summary values and a short straight trace.
SimResult Result(const std::string& world, const std::string& planner, double k_perc, double error, double std_m,
                 double w, double features, double speed, int failures) {
  SimResult r;
  r.options.world = world;
  r.options.planner = planner;
  r.options.k_perc = k_perc;
  r.options.runs = 4;
  for (int i = 0; i < 4; ++i) {
    RunResult run;
    RunMetrics& m = run.metrics;
    m.run = i;
    m.final_pos_error_m = error;
    m.mean_pos_std_m = std_m;
    m.mean_angular_velocity_rad_s = w;
    m.mean_features_in_fov = features;
    m.mean_speed_m_s = speed;
    m.vio_failure = i < failures;
    m.goal_reached = !m.vio_failure;
    m.end_reason = m.vio_failure ? EndReason::kVioFailure : EndReason::kGoal;
    m.plans.new_plan = 5 + i;
    m.plans.incumbent_kept = 3;
    m.plans.braking = 1;
    m.plans.no_solution = 2;
    for (int k = 0; k < 10; ++k) {
      FrameRecord f;
      f.t = k / 15.0;
      f.p_true = Vec3(0.4 * k, 0.1 * i, 1.2);
      f.features_in_fov = 100 + k;
      f.has_pos_std = k > 0;
      f.pos_std_m = 0.01;
      f.angular_velocity = 0.1 * k;
      run.frames.push_back(f);
    }
    r.runs.push_back(run);
  }
  r.summary = Summarize(r.runs);
  return r;
}

TEST(SimReport, PercentDifferenceIsRelativeToTheOriginal) {
  EXPECT_NEAR(PercentDifference(0.141, 0.114), -19.1, 0.05);  // the paper's indoor error row
  EXPECT_NEAR(PercentDifference(97.892, 103.806), 6.0, 0.05);
  EXPECT_TRUE(std::isnan(PercentDifference(0.0, 1.0)));
  EXPECT_TRUE(std::isnan(PercentDifference(std::nan(""), 1.0)));
}

TEST(SimReport, MetricsJsonHoldsTheRunsAndTheSummaryFields) {
  SimResult r = Result("indoor", "aware", 100.0, 0.1, 0.02, 1.0, 100.0, 1.3, 1);
  r.runs[1].metrics.mean_pos_std_m = std::nan("");
  const nlohmann::json j = MetricsDocument({r});
  ASSERT_TRUE(j.contains("runs"));
  ASSERT_EQ(j["runs"].size(), 4u);
  EXPECT_TRUE(j["runs"][1]["mean_pos_std_m"].is_null()) << "NaN is written as null";
  EXPECT_EQ(j["runs"][0]["vio_failure"], true);
  EXPECT_EQ(j["runs"][0]["end"], "vio_failure");
  const nlohmann::json& s = j["summary"];
  for (const char* key : {"mean_final_pos_error_m", "mean_rms_pos_error_m", "mean_pos_std_m", "mean_angular_velocity_rad_s",
                          "mean_features_in_fov", "mean_speed_m_s", "vio_failures", "collisions", "goal_reached"})
    EXPECT_TRUE(s.contains(key)) << key;
  EXPECT_EQ(s["vio_failures"], 1);
  EXPECT_EQ(s["goal_reached"], 3);
  EXPECT_DOUBLE_EQ(s["mean_final_pos_error_m"].get<double>(), 0.1);
  EXPECT_EQ(j["planner"], "aware");
  // The planned frames by outcome, per run and over the runs.
  const nlohmann::json& plans = j["runs"][2]["plan_frames"];
  EXPECT_EQ(plans["new_plan"], 7);
  EXPECT_EQ(plans["incumbent_kept"], 3);
  EXPECT_EQ(plans["braking"], 1);
  EXPECT_EQ(plans["no_solution"], 2);
  EXPECT_EQ(plans["other"], 0);
  EXPECT_EQ(s["plan_frames"]["new_plan"], 5 + 6 + 7 + 8);
  EXPECT_EQ(s["plan_frames"]["incumbent_kept"], 12);
  EXPECT_EQ(s["plan_frames"]["braking"], 4);
  EXPECT_EQ(s["plan_frames"]["no_solution"], 8);
}

TEST(SimReport, AComparisonDocumentTagsEachRunWithItsPlanner) {
  const nlohmann::json j = MetricsDocument({Result("road", "agnostic", 0.0, 0.2, 0.03, 0.8, 45.0, 2.4, 0),
                                            Result("road", "aware", 100.0, 0.15, 0.02, 0.7, 50.0, 2.2, 0)});
  ASSERT_EQ(j["runs"].size(), 8u);
  EXPECT_EQ(j["runs"][0]["planner"], "agnostic");
  EXPECT_EQ(j["runs"][7]["planner"], "aware");
  EXPECT_DOUBLE_EQ(j["summary"]["aware"]["mean_features_in_fov"].get<double>(), 50.0);
  EXPECT_EQ(j["planners"].size(), 2u);
}

TEST(SimReport, TheReportHasThePaperStyleTableBesideThePapersNumbers) {
  const std::string md = ReportMarkdown({Result("indoor", "agnostic", 0.0, 0.2, 0.04, 1.6, 90.0, 1.4, 1),
                                         Result("indoor", "aware", 100.0, 0.15, 0.03, 1.2, 99.0, 1.33, 0)},
                                        {"top_down.png"});
  EXPECT_NE(md.find("| mean final pos. est. error [m] | 0.200 | 0.150 | -25.0 % | 0.141 | 0.114 | -19.1 % |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| mean angular velocity [rad/s] | 1.600 | 1.200 | -25.0 % | 1.390 | 1.052 | -24.3 % |"),
            std::string::npos);
  EXPECT_NE(md.find("| mean feature number in FOV | 90.0 | 99.0 | +10.0 % | 97.9 | 103.8 | +6.0 % |"), std::string::npos);
  EXPECT_NE(md.find("| VIO failures | 1 / 4 | 0 / 4 | | 2 / 12 | 0 / 12 | |"), std::string::npos);
  EXPECT_NE(md.find("![top_down.png](top_down.png)"), std::string::npos);
  // One planner: no comparison.
  const std::string one = ReportMarkdown({Result("box", "aware", 100.0, 0.1, 0.02, 1.0, 100.0, 1.0, 0)}, {});
  EXPECT_EQ(one.find("Comparison"), std::string::npos);
  EXPECT_NE(one.find("| aware | 100 | 1 | 4 / 4 |"), std::string::npos) << one;
  EXPECT_NE(one.find("| 26 / 12 / 4 / 8 / 0 |\n"), std::string::npos) << "the summary's plan frames: " << one;
  EXPECT_NE(one.find("| 8 / 3 / 1 / 2 / 0 |\n"), std::string::npos) << "run 3's plan frames: " << one;
  EXPECT_EQ(one.find("no-solution frames"), std::string::npos);
}

// The aware planner's traces apart from the agnostic one's, so that neither hides the other.
std::vector<SimResult> TwoPlanners() {
  SimResult aware = Result("box", "aware", 100.0, 0.15, 0.02, 0.7, 50.0, 2.2, 0);
  for (RunResult& run : aware.runs)
    for (FrameRecord& f : run.frames) {
      f.p_true.y() += 1.0;
      f.features_in_fov += 30;
      f.pos_std_m += 0.01;
      f.angular_velocity += 0.5;
    }
  return {Result("box", "agnostic", 0.0, 0.2, 0.03, 0.8, 45.0, 2.4, 0), aware};
}

// A fresh folder under the system temp dir, removed by the destructor.
struct Folder {
  explicit Folder(const std::string& name) : path(std::filesystem::temp_directory_path() / name) {
    std::filesystem::remove_all(path);
  }
  ~Folder() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  std::filesystem::path path;
};

std::string Read(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(SimReport, WritesMetricsRecordsReportAndFourMatplotlibFigures) {
  const World w = MakeWorld("box").value();
  const Folder dir("paplan_sim_report_test");
  Plotter plotter;  // /usr/bin/python3 with python3-matplotlib (tools/setup.sh installs it)
  ASSERT_TRUE(WriteSimOutputs(dir.path.string(), w, TwoPlanners(), &plotter).ok());
  ASSERT_EQ(plotter.warning(), "") << "tools/setup.sh installs python3-matplotlib";
  std::ifstream f(dir.path / "metrics.json");
  const nlohmann::json j = nlohmann::json::parse(f);
  EXPECT_EQ(j["runs"].size(), 8u);
  for (const char* file : {"frames.csv", "world.json", "report.md"})
    EXPECT_TRUE(std::filesystem::is_regular_file(dir.path / file)) << file;
  const std::string md = Read(dir.path / "report.md");
  for (const char* png : {"top_down.png", "features_in_view.png", "pos_std.png", "angular_velocity.png"}) {
    const cv::Mat image = cv::imread((dir.path / png).string());
    ASSERT_FALSE(image.empty()) << png;
    EXPECT_GE(image.cols, 900) << png;
    // Drawn, not blank: the planners' red and blue lines are there.
    cv::Mat red, blue;
    cv::inRange(image, cv::Scalar(0, 0, 150), cv::Scalar(90, 90, 255), red);
    cv::inRange(image, cv::Scalar(120, 60, 0), cv::Scalar(255, 160, 80), blue);
    EXPECT_GT(cv::countNonZero(red), 300) << png;  // more than the legend entry
    EXPECT_GT(cv::countNonZero(blue), 300) << png;
    EXPECT_NE(md.find(std::string("](") + png + ")"), std::string::npos) << png;
  }
  EXPECT_EQ(WriteSimOutputs("/proc/forbidden/x", w, TwoPlanners()).code(), core::StatusCode::kInvalidArgument);
}

TEST(SimReport, WithoutPythonOrMatplotlibThereIsOneWarningAndNoFigures) {
  const World w = MakeWorld("box").value();
  const Folder dir("paplan_sim_report_nopython"), fake("paplan_sim_report_fake_matplotlib");
  {
    Plotter plotter("/nonexistent/python3");
    ASSERT_TRUE(WriteSimOutputs(dir.path.string(), w, TwoPlanners(), &plotter).ok());
    EXPECT_NE(plotter.warning().find("/nonexistent/python3"), std::string::npos) << plotter.warning();
    EXPECT_EQ(plotter.warning().find('\n'), std::string::npos);
    EXPECT_FALSE(std::filesystem::exists(dir.path / "top_down.png"));
    EXPECT_TRUE(std::filesystem::exists(dir.path / "frames.csv"));
    EXPECT_EQ(Read(dir.path / "report.md").find(".png"), std::string::npos) << "no figure is shown";
    // After the first failure the plotter does not try again.
    std::vector<std::string> written;
    EXPECT_FALSE(plotter.Draw("run", dir.path.string(), &written));
    EXPECT_TRUE(written.empty());
  }
  {
    // A matplotlib that cannot be imported, found first on PYTHONPATH.
    std::filesystem::create_directories(fake.path / "matplotlib");
    std::ofstream(fake.path / "matplotlib" / "__init__.py") << "raise ImportError('no matplotlib here')\n";
    const char* old = std::getenv("PYTHONPATH");
    const std::string saved = old ? old : "";
    setenv("PYTHONPATH", fake.path.c_str(), 1);
    Plotter plotter;
    const Status s = WriteSimOutputs(dir.path.string(), w, TwoPlanners(), &plotter);
    if (old) {
      setenv("PYTHONPATH", saved.c_str(), 1);
    } else {
      unsetenv("PYTHONPATH");
    }
    ASSERT_TRUE(s.ok());
    EXPECT_NE(plotter.warning().find("matplotlib"), std::string::npos) << plotter.warning();
    EXPECT_FALSE(std::filesystem::exists(dir.path / "pos_std.png"));
  }
}

}  // namespace
}  // namespace paplan::sim
