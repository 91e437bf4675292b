// `paplan sim` with the project's planner: a short deterministic flight, its outputs, the
// same seed giving the same metrics, and bad options.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "testing/run_command.h"

namespace paplan {
namespace {

using nlohmann::json;

class SimCommand : public ::testing::Test {
 protected:
  testing::CommandResult Sim(const std::string& args) {
    return testing::RunCommand(std::string(PAPLAN_BINARY) + " sim " + args, dir_.path());
  }
  testing::TempDir dir_;
};

// The agnostic planner flies the plane at up to 3.8 m/s under 8 ms of exposure and loses the
// VIO now and then (1 of the 16 flights of seed 3's runs 1–8 for both planners, 0.3 m before the
// goal): of 2 runs per planner, one must arrive, and none may collide.
TEST_F(SimCommand, FliesTheOpenWorldToTheGoalAndWritesTheReport) {
  const auto out = dir_.path() / "plane";
  const auto r = Sim("--world plane --compare --runs 2 --seed 3 --candidates 200 --max-duration-s 15 --out '" +
                     out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("sim:"), std::string::npos);  // progress on stderr
  const json metrics = json::parse(testing::ReadFile(out / "metrics.json"));
  for (const char* planner : {"aware", "agnostic"}) {
    const json& s = metrics["summary"][planner];
    EXPECT_GE(s["goal_reached"].get<int>(), 1) << planner;
    EXPECT_EQ(s["collisions"], 0) << planner;
    EXPECT_LE(s["vio_failures"].get<int>(), 1) << planner;
    ASSERT_TRUE(s["mean_final_pos_error_m"].is_number()) << planner;
    EXPECT_LT(s["mean_final_pos_error_m"].get<double>(), 0.5);
  }
  const std::string report = testing::ReadFile(out / "report.md");
  EXPECT_NE(report.find("original"), std::string::npos);
  EXPECT_NE(report.find("proposed"), std::string::npos);
  for (const char* png : {"top_down.png", "features_in_view.png", "pos_std.png", "angular_velocity.png"})
    EXPECT_TRUE(std::filesystem::exists(out / png)) << png;
}

// The indoor room (docs/simulator.md, "Worlds") with the real planner: the box blocks the
// straight line, and both planners fly round it to the goal (within the mission's 0.3 m)
// without touching anything. The myopic planner may still stop in front of the box now and
// then (docs/simulator.md, Results): 2 of 3 runs per planner must arrive.
TEST_F(SimCommand, BothPlannersFlyTheIndoorRoomRoundTheBoxToTheGoal) {
  const auto out = dir_.path() / "indoor";
  const auto r = Sim("--world indoor --compare --runs 3 --seed 1 --candidates 3000 --max-duration-s 10 --out '" +
                     out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json metrics = json::parse(testing::ReadFile(out / "metrics.json"));
  for (const char* planner : {"aware", "agnostic"}) {
    EXPECT_GE(metrics["summary"][planner]["goal_reached"].get<int>(), 2) << planner;
    EXPECT_EQ(metrics["summary"][planner]["collisions"], 0) << planner;
  }
  for (const json& run : metrics["runs"]) {
    if (run["end"] != "goal") continue;
    // Round the box: the straight line is 3.7 m to the 0.3 m goal circle; the way round is longer.
    EXPECT_GT(run["path_length_m"].get<double>(), 3.8) << run["planner"] << " run " << run["run"];
  }
}

TEST_F(SimCommand, TheSameSeedGivesTheSameMetrics) {
  const auto a = dir_.path() / "a", b = dir_.path() / "b";
  const std::string args = "--world plane --runs 1 --seed 5 --candidates 150 --max-duration-s 6 --threads ";
  ASSERT_EQ(Sim(args + "1 --out '" + a.string() + "'").exit_code, 0);
  ASSERT_EQ(Sim(args + "2 --out '" + b.string() + "'").exit_code, 0);
  EXPECT_EQ(testing::ReadFile(a / "metrics.json"), testing::ReadFile(b / "metrics.json"));
}

// --v-max is the planner's speed limit and --yaw-mode the rule planned and flown: the same
// open flight is slower than v_max with it and faster without (the default planner.v_max is
// 5 m/s), and the progress line names both.
TEST_F(SimCommand, TheSpeedLimitAndTheYawRuleReachThePlannerAndTheVehicle) {
  const std::string args = "--world plane --planner agnostic --runs 1 --seed 3 --candidates 200 --max-duration-s 15";
  const auto slow = dir_.path() / "slow", fast = dir_.path() / "fast";
  const auto r = Sim(args + " --v-max 1.5 --yaw-mode velocity --out '" + slow.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("yaw velocity, v_max 1.5 m/s"), std::string::npos) << r.err;
  ASSERT_EQ(Sim(args + " --out '" + fast.string() + "'").exit_code, 0);
  const json s = json::parse(testing::ReadFile(slow / "metrics.json"));
  const json f = json::parse(testing::ReadFile(fast / "metrics.json"));
  EXPECT_EQ(s["runs"][0]["collision"], false);
  EXPECT_GT(s["runs"][0]["path_length_m"].get<double>(), 3.0);
  EXPECT_LE(s["runs"][0]["mean_speed_m_s"].get<double>(), 1.5);
  EXPECT_GT(f["runs"][0]["mean_speed_m_s"].get<double>(), 1.5);
}

TEST_F(SimCommand, RejectsBadOptionsWithExitTwo) {
  const std::string out = " --out '" + (dir_.path() / "x").string() + "'";
  for (const auto& [args, field] : std::vector<std::pair<std::string, std::string>>{
           {"--world mars" + out, "world"},
           {"--planner clever" + out, "--planner"},
           {"--runs 0" + out, "--runs"},
           {"--world plane", "--out"},
           {"--backend gpu" + out, "--backend"},
           {"--yaw-mode sideways" + out, "--yaw-mode"},
           {"--v-max 0" + out, "--v-max"},
           {"--v-max nan" + out, "--v-max"}}) {
    const auto r = Sim(args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << args;
    EXPECT_NE(r.err.find(field), std::string::npos) << args << ": " << r.err;
  }
}

}  // namespace
}  // namespace paplan
