// `paplan plan FRAME.json`: the SPEC §9 output, determinism across thread counts, and the
// exit-2 contract for bad frames.
#include <gtest/gtest.h>

#include <cmath>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "paplan/core/config.h"
#include "testing/run_command.h"
#include "testing/sanitized.h"

namespace paplan {
namespace {

using nlohmann::json;

// A 160×120 depth image (f = 96.66, the RAPPIDS planning camera) of a wall 8 m ahead with a
// 0.6 m wide pillar at 3 m, slightly left of the centre.
void WriteDepth(const std::filesystem::path& path) {
  cv::Mat m(120, 160, CV_16UC1, cv::Scalar(8000));
  for (int v = 0; v < 120; ++v)
    for (int u = 60; u < 80; ++u) m.at<std::uint16_t>(v, u) = 3000;
  cv::imwrite(path.string(), m);
}

json Frame() {
  json features = json::array();
  for (int i = 0; i < 80; ++i) features.push_back({8.0, -3.0 + 0.4 * (i % 16), 0.2 + 0.5 * (i / 16)});
  return json{{"depth", {{"path", "depth.png"}, {"scale_m", 0.001}}},
              {"camera", {{"fx", 96.66}, {"fy", 96.66}, {"cx", 80}, {"cy", 60}, {"width", 160}, {"height", 120}}},
              {"state", {{"p", {0, 0, 1.5}}, {"v", {0.5, 0, 0}}, {"a", {0, 0, 0}}, {"yaw", 0.0}}},
              {"goal", {10, 0, 1.5}},
              {"features", features},
              {"planner", {{"candidates", 300}, {"seed", 7}, {"invalid_depth", "max_range"}}}};
}

class PlanCommand : public ::testing::Test {
 protected:
  void SetUp() override { WriteDepth(dir_.path() / "depth.png"); }
  testing::CommandResult Plan(const json& frame, const std::string& extra = "") {
    const auto path = dir_.path() / "frame.json";
    testing::WriteFile(path, frame.dump());
    return testing::RunCommand(std::string(PAPLAN_BINARY) + " plan '" + path.string() + "' " + extra, dir_.path());
  }
  void ExpectBadInput(const testing::CommandResult& r, const std::string& field) {
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find(field), std::string::npos) << "expected " << field << " in: " << r.err;
  }
  testing::TempDir dir_;
};

TEST_F(PlanCommand, PrintsTheChoiceAndCountersThatAddUp) {
  const auto r = Plan(Frame());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json out = json::parse(r.out);
  EXPECT_EQ(out["status"], "ok");
  const json& b = out["best"];
  for (const char* k : {"p0", "v0", "a0", "pf"}) EXPECT_EQ(b[k].size(), 3u) << k;
  EXPECT_GT(b["T"].get<double>(), 0.0);
  // c_tot = k_perc c_perc + c_speed (SPEC §7), plus rest_cost for a tight rest: the defaults'.
  const core::PlannerConfig defaults;
  const double extra = b["c_tot"].get<double>() - defaults.k_perc * b["c_perc"].get<double>() - b["c_speed"].get<double>();
  EXPECT_TRUE(std::fabs(extra) < 1e-9 || std::fabs(extra - defaults.rest_cost) < 1e-9) << b.dump();
  const json& c = out["counters"];
  EXPECT_EQ(c["generated"], 300);
  EXPECT_EQ(c["generated"].get<long long>(), c["pruned"].get<long long>() + c["infeasible"].get<long long>() +
                                                 c["colliding"].get<long long>() +
                                                 c["perception_degenerate"].get<long long>() +
                                                 c["evaluated"].get<long long>());
  EXPECT_GT(c["pyramids"].get<int>(), 0);
  EXPECT_GT(c["colliding"].get<int>(), 0);  // the pillar and the wall reject some candidates
  // Of the pruned, those cut short inside the perception cost (the default backend cuts).
  EXPECT_GE(c["perception_cut"].get<long long>(), 0);
  EXPECT_LE(c["perception_cut"].get<long long>(), c["pruned"].get<long long>());
  for (const char* k : {"generate", "feasibility", "collision", "perception", "total"})
    EXPECT_TRUE(c["stage_ms"][k].is_number()) << k;
  EXPECT_TRUE(c["overrun_ms"].is_number());
  // The chosen end point keeps clear of the pillar (x ≈ 3 m, |y| ≤ 0.3 m) by the planning radius.
  const double x = b["pf"][0], y = b["pf"][1];
  EXPECT_FALSE(x > 3.0 - 0.46 && std::fabs(y) < 0.3 + 0.46) << x << ", " << y;
}

TEST_F(PlanCommand, OneAndTwoThreadsPrintTheSameChoiceAndCounts) {
  const json one = json::parse(Plan(Frame(), "--threads 1").out);
  const json two = json::parse(Plan(Frame(), "--threads 2").out);
  EXPECT_EQ(one["best"], two["best"]);
  json c1 = one["counters"], c2 = two["counters"];
  c1.erase("stage_ms");
  c2.erase("stage_ms");
  c1.erase("overrun_ms");
  c2.erase("overrun_ms");
  EXPECT_EQ(c1, c2);
}

// deadline_hit: budget mode's search stopped at its deadline (nothing cancels a `paplan plan`
// search, so in budget mode that is its only way out); a fixed count (deterministic mode) has no
// deadline to hit.
TEST_F(PlanCommand, BudgetModeReturnsTheBestSoFar) {
  json f = Frame();
  f["planner"].erase("candidates");
  // The deadline counts from frame arrival, mesh build included.
  f["planner"]["budget_ms"] = 400 * testing::kWallClockScale;
  const auto r = Plan(f, "--threads 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json out = json::parse(r.out);
  EXPECT_TRUE(out["counters"]["deadline_hit"].get<bool>());
  EXPECT_GT(out["counters"]["generated"].get<int>(), 0);
  const auto fixed = Plan(Frame(), "--threads 2");
  ASSERT_EQ(fixed.exit_code, 0) << fixed.err;
  const json counted = json::parse(fixed.out);
  EXPECT_FALSE(counted["counters"]["deadline_hit"].get<bool>());
  EXPECT_EQ(counted["counters"]["generated"], 300);
}

TEST_F(PlanCommand, RejectsBadFramesNamingTheField) {
  json f = Frame();
  f["depth"]["path"] = "missing.png";
  ExpectBadInput(Plan(f), "depth.path");
  f = Frame();
  f["camera"]["width"] = 320;
  ExpectBadInput(Plan(f), "camera.width");
  f = Frame();
  f["state"].erase("v");
  ExpectBadInput(Plan(f), "state.v");
  f = Frame();
  f["planner"]["v_max"] = -1;
  ExpectBadInput(Plan(f), "planner.v_max");
  ExpectBadInput(Plan(Frame(), "--backend warp"), "--backend");
  ExpectBadInput(Plan(Frame(), "--threads -3"), "--threads");
}

}  // namespace
}  // namespace paplan
