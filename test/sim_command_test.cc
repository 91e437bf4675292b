// `paplan sim` with the project's planner: a short deterministic flight, its outputs, the
// same seed giving the same metrics, and bad options.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "paplan/core/planner_options.h"
#include "paplan/core/types.h"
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

// The --world help is the catalogue's: the scenes, then the test worlds apart.
TEST_F(SimCommand, TheWorldHelpListsTheCatalogue) {
  const auto r = Sim("--help");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("indoor|road|forest|forest_dense|forest_dense_thick (or a test world: plane|box|blank_wall)"),
            std::string::npos)
      << r.out;
}

// Every planner option has a flag of its name (core/planner_options.h); --seed, --k-perc,
// --candidates, --budget-ms and --threads keep the simulator's own meanings (the runs' seed,
// the aware runs' weight, the mode).
TEST_F(SimCommand, TheHelpListsAFlagForEveryPlannerOption) {
  const auto r = Sim("--help");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const core::PlannerOption& o : core::PlannerOptions()) {
    const std::string flag = core::SimFlagName(o.name) + " ";
    EXPECT_NE(r.out.find(flag), std::string::npos) << flag;
  }
  EXPECT_NE(r.out.find("--profile"), std::string::npos);
  EXPECT_NE(r.out.find("--print-config"), std::string::npos);
}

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
  for (const char* png : {"top_down.png", "features_in_view.png", "pos_std.png", "angular_velocity.png"}) {
    EXPECT_TRUE(std::filesystem::exists(out / png)) << png;  // drawn by matplotlib
    EXPECT_NE(report.find(std::string("(") + png + ")"), std::string::npos) << png;
  }
  EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
  // frames.csv: a row per frame of every run, the last row of each run giving its final error.
  std::istringstream csv(testing::ReadFile(out / "frames.csv"));
  std::string header, line;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("planner,k_perc,run,frame,t_s,x_true_m", 0), 0u) << header;
  std::vector<std::vector<double>> rows;  // the numeric columns 2.. of each row, no quoted fields here
  while (std::getline(csv, line)) {
    std::vector<double> row;
    std::istringstream fields(line);
    std::string field;
    for (int c = 0; std::getline(fields, field, ','); ++c)
      if (c >= 1 && c <= 10) row.push_back(std::stod(field));
    rows.push_back(row);
  }
  std::size_t next = 0;
  for (const json& run : metrics["runs"]) {
    next += run["frames"].get<std::size_t>();
    ASSERT_LE(next, rows.size());
    const std::vector<double>& last = rows[next - 1];  // k_perc, run, frame, t, p_true, p_est
    EXPECT_EQ(last[1], run["run"].get<double>());
    EXPECT_EQ(last[2] + 1, run["frames"].get<double>());
    const double error = std::sqrt(std::pow(last[7] - last[4], 2) + std::pow(last[8] - last[5], 2) +
                                   std::pow(last[9] - last[6], 2));
    EXPECT_NEAR(error, run["final_pos_error_m"].get<double>(), 1e-6);
  }
  EXPECT_EQ(next, rows.size());
}

// The fidelity options (docs/simulator.md): the D435 depth sensor, one frame of planning latency,
// the rigid-body vehicle and the VIO's oracle map fly together, and metrics.json and report.md
// say which were used; the defaults are written too.
TEST_F(SimCommand, TheDepthSensorAndTheLatencyAreOptionsThatTheOutputsName) {
  const auto out = dir_.path() / "fidelity", plain = dir_.path() / "plain";
  const auto r = Sim("--world plane --runs 1 --seed 3 --candidates 200 --max-duration-s 4 --depth-sensor d435 "
                     "--latency-frames 1 --vehicle rigid --vio-map true --out '" + out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json metrics = json::parse(testing::ReadFile(out / "metrics.json"));
  EXPECT_EQ(metrics["depth_sensor"], "d435");
  EXPECT_EQ(metrics["latency_frames"], 1);
  EXPECT_EQ(metrics["vehicle"], "rigid");
  EXPECT_EQ(metrics["vio_map"], "true");
  EXPECT_EQ(metrics["summary"]["collisions"], 0);
  EXPECT_GT(metrics["runs"][0]["path_length_m"].get<double>(), 1.0);
  EXPECT_NE(testing::ReadFile(out / "report.md").find("sensor model `d435`; planning latency 1 frame(s)"),
            std::string::npos);
  ASSERT_EQ(Sim("--world plane --runs 1 --seed 3 --candidates 200 --max-duration-s 4 --out '" + plain.string() + "'")
                .exit_code,
            0);
  const json defaults = json::parse(testing::ReadFile(plain / "metrics.json"));
  EXPECT_EQ(defaults["depth_sensor"], "default");
  EXPECT_EQ(defaults["latency_frames"], 0);
  EXPECT_EQ(defaults["vehicle"], "perfect");
  EXPECT_EQ(defaults["vio_map"], "estimated");
  EXPECT_NE(defaults["runs"][0]["path_length_m"], metrics["runs"][0]["path_length_m"]);
}

// --faults (docs/fault_injection.md): the outputs name the spec and count what acted, and
// frames.csv marks each frame's faults.
TEST_F(SimCommand, InjectedFaultsAreNamedAndCountedInTheOutputs) {
  const auto out = dir_.path() / "faults";
  const auto r = Sim("--world plane --runs 1 --seed 3 --candidates 200 --max-duration-s 3 "
                     "--faults 'depth_drop:p=0.3;gust:rate=2,mps=1' --out '" + out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json metrics = json::parse(testing::ReadFile(out / "metrics.json"));
  EXPECT_EQ(metrics["faults"], "depth_drop:p=0.3,burst=3;gust:rate=2,mps=1");
  const json& injected = metrics["runs"][0]["injected"];
  EXPECT_GT(injected["depth_drop"].get<int>(), 0);
  EXPECT_EQ(injected["vio_jump"], 0);
  EXPECT_EQ(metrics["summary"]["injected"], injected);
  EXPECT_EQ(metrics["runs"][0]["unplanned_frames"], injected["depth_drop"]);
  const std::string csv = testing::ReadFile(out / "frames.csv");
  std::size_t marked = 0;
  for (std::size_t at = csv.find(",dropped,depth_drop"); at != std::string::npos; at = csv.find(",dropped,depth_drop", at + 1))
    ++marked;
  EXPECT_EQ(marked, injected["depth_drop"].get<std::size_t>());
  EXPECT_NE(testing::ReadFile(out / "report.md").find("injected faults `depth_drop:p=0.3,burst=3;gust:rate=2,mps=1`"),
            std::string::npos);
}

// Without matplotlib the flights and their data are written, with one warning line and no figures.
TEST_F(SimCommand, WithoutPythonItWarnsOnceAndWritesEverythingButTheFigures) {
  const auto out = dir_.path() / "nopython";
  const auto r = testing::RunCommand("PAPLAN_SIM_PYTHON=/nonexistent/python3 " + std::string(PAPLAN_BINARY) +
                                         " sim --world plane --compare --runs 1 --candidates 100 --max-duration-s 1 --out '" +
                                         out.string() + "'",
                                     dir_.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream err(r.err);
  int warnings = 0;
  for (std::string line; std::getline(err, line);)
    if (line.find("warning") != std::string::npos) {
      ++warnings;
      EXPECT_NE(line.find("/nonexistent/python3"), std::string::npos) << line;
    }
  EXPECT_EQ(warnings, 1) << r.err;
  for (const char* f : {"metrics.json", "frames.csv", "world.json", "report.md"})
    EXPECT_TRUE(std::filesystem::exists(out / f)) << f;
  EXPECT_FALSE(std::filesystem::exists(out / "top_down.png"));
  json summary;
  EXPECT_NO_THROW(summary = json::parse(r.out)) << "stdout is still the summary";
}

// The indoor room (docs/simulator.md, "Worlds") with the real planner: the box blocks the
// straight line, and both planners fly round it to the goal (within the mission's 0.3 m)
// without touching anything. The myopic planner may still stop in front of the box now and
// then (docs/results/paper_comparison.md, "indoor (8 ms)"): 2 of 3 runs per planner must arrive.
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
    // Round the box: the straight line, 3.7 m to the 0.3 m goal circle, passes 0.2 m from the
    // box's edge, less than the true radius (0.26 m); the way round is longer and keeps it.
    EXPECT_GT(run["path_length_m"].get<double>(), 3.72) << run["planner"] << " run " << run["run"];
    EXPECT_GT(run["min_clearance_m"].get<double>(), 0.26) << run["planner"] << " run " << run["run"];
  }
}

TEST_F(SimCommand, TheSameSeedGivesTheSameMetrics) {
  const auto a = dir_.path() / "a", b = dir_.path() / "b";
  const std::string args = "--world plane --runs 1 --seed 5 --candidates 150 --max-duration-s 6 --threads ";
  ASSERT_EQ(Sim(args + "1 --out '" + a.string() + "'").exit_code, 0);
  ASSERT_EQ(Sim(args + "2 --out '" + b.string() + "'").exit_code, 0);
  EXPECT_EQ(testing::ReadFile(a / "metrics.json"), testing::ReadFile(b / "metrics.json"));
}

// --yaw-mode aware with --yaw-spread: the planner plans the aware rule with that spread (the
// progress line says so) and the flight reaches the open world's goal.
TEST_F(SimCommand, TheAwareYawRuleAndItsSpreadReachThePlanner) {
  const auto out = dir_.path() / "aware";
  const auto r = Sim("--world plane --planner aware --runs 1 --seed 3 --candidates 300 --max-duration-s 20 "
                     "--yaw-mode aware --yaw-spread 0.5 --out '" + out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("yaw aware (spread 0.500 rad)"), std::string::npos) << r.err;
  const json m = json::parse(testing::ReadFile(out / "metrics.json"));
  EXPECT_EQ(m["runs"][0]["end"], "goal") << m["runs"][0].dump();
  EXPECT_EQ(m["runs"][0]["collision"], false);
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

// The named columns of DIR/frames.csv, one row per frame (every run), as numbers.
std::vector<std::vector<double>> FramesColumns(const std::filesystem::path& dir,
                                               const std::vector<std::string>& names) {
  std::istringstream csv(testing::ReadFile(dir / "frames.csv"));
  std::string line, cell;
  std::getline(csv, line);
  std::vector<std::string> header;
  for (std::istringstream h(line); std::getline(h, cell, ',');) header.push_back(cell);
  std::vector<std::size_t> index;
  for (const std::string& name : names) {
    const auto it = std::find(header.begin(), header.end(), name);
    EXPECT_NE(it, header.end()) << name;
    index.push_back(static_cast<std::size_t>(it - header.begin()));
  }
  std::vector<std::vector<double>> rows;
  while (std::getline(csv, line)) {
    std::vector<std::string> cells;
    for (std::istringstream r(line); std::getline(r, cell, ',');) cells.push_back(cell);
    std::vector<double> row;
    for (std::size_t k : index) row.push_back(k < cells.size() ? std::stod(cells[k]) : std::nan(""));
    rows.push_back(row);
  }
  return rows;
}

// The sampling options reach the planner: the progress line names them, and a tight altitude
// band keeps the flight near the goal's height (1.2 m), which SPEC §2's sampling at the
// body's attitude, unbanded, leaves (the aware planner goes down to the floor's features).
TEST_F(SimCommand, TheSamplingOptionsReachThePlanner) {
  const std::string args = "--world plane --runs 1 --seed 3 --candidates 200 --max-duration-s 15";
  // The lowest true height of the flight.
  auto lowest = [](const std::filesystem::path& dir) {
    double low = 1e9;
    for (const std::vector<double>& row : FramesColumns(dir, {"z_true_m"})) low = std::min(low, row[0]);
    return low;
  };
  const auto banded = dir_.path() / "banded", spec = dir_.path() / "spec";
  const auto b = Sim(args + " --altitude-band 0.2 --rescue-candidates 64 --out '" + banded.string() + "'");
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_NE(b.err.find("sampling level, altitude band 0.2 m, rest clearance 0.4 m, rescue 64"), std::string::npos)
      << b.err;
  const auto p = Sim(args + " --sampling-attitude body --altitude-band 0 --rest-clearance 0 --rescue-candidates 0 --out '" +
                     spec.string() + "'");
  ASSERT_EQ(p.exit_code, 0) << p.err;
  EXPECT_NE(p.err.find("sampling body, altitude band 0 m, rest clearance 0 m, rescue 0"), std::string::npos) << p.err;
  EXPECT_GT(lowest(banded), 1.2 - 0.2 - 0.05);
  EXPECT_LT(lowest(spec), 1.2 - 0.2 - 0.05);
}

// The tilt limit reaches the planner: with 20° no frame of the flight tilts more (the vehicle
// tracks the plan exactly, so its attitude is the plan's), and without a limit the agnostic
// planner's launch does (the attitude from frames.csv's true quaternion).
TEST_F(SimCommand, TheTiltLimitBoundsTheFlownAttitude) {
  const std::string args = "--world plane --planner agnostic --runs 1 --seed 3 --candidates 300 --max-duration-s 6";
  // The steepest true tilt of the flight, from the true attitude's quaternion.
  auto steepest = [](const std::filesystem::path& dir) {
    double deg = 0.0;
    for (const std::vector<double>& q : FramesColumns(dir, {"qx_true", "qy_true"}))
      deg = std::max(deg, std::acos(std::clamp(1.0 - 2.0 * (q[0] * q[0] + q[1] * q[1]), -1.0, 1.0)) * 180.0 /
                              core::kPi);
    return deg;
  };
  const auto limited = dir_.path() / "limited", free = dir_.path() / "free";
  const auto l = Sim(args + " --tilt-max-deg 20 --out '" + limited.string() + "'");
  ASSERT_EQ(l.exit_code, 0) << l.err;
  EXPECT_NE(l.err.find("tilt limit 20 deg"), std::string::npos) << l.err;
  const auto f = Sim(args + " --tilt-max-deg 90 --out '" + free.string() + "'");
  ASSERT_EQ(f.exit_code, 0) << f.err;
  EXPECT_LE(steepest(limited), 20.0 + 1e-6);
  EXPECT_GT(steepest(free), 25.0);
}

// --planner FILE.json takes FRAME.json's `planner` object: the same flight as the same settings
// given as flags, and the flags override the file's values. --print-config says what the
// options resolved to, and flies nothing.
TEST_F(SimCommand, APlannerFileIsTheSameAsItsFlags) {
  const auto file = dir_.path() / "planner.json";
  testing::WriteFile(file, R"({"profile": "paper", "tilt_max_deg": 30, "yaw_mode": "aware", "candidates": 150})");
  const std::string args = " --world plane --runs 1 --seed 3 --max-duration-s 6";
  const auto from_file = dir_.path() / "file", from_flags = dir_.path() / "flags";
  const auto a = Sim("--planner '" + file.string() + "'" + args + " --out '" + from_file.string() + "'");
  ASSERT_EQ(a.exit_code, 0) << a.err;
  EXPECT_NE(a.err.find("planner aware (k_perc 100)"), std::string::npos) << a.err;
  EXPECT_NE(a.err.find("tilt limit 30 deg"), std::string::npos) << a.err;
  const auto b = Sim("--profile paper --tilt-max-deg 30 --yaw-mode aware --candidates 150" + args + " --out '" +
                     from_flags.string() + "'");
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_EQ(testing::ReadFile(from_file / "metrics.json"), testing::ReadFile(from_flags / "metrics.json"));

  const auto printed = Sim("--planner '" + file.string() + "' --tilt-max-deg 20 --print-config");
  ASSERT_EQ(printed.exit_code, 0) << printed.err;
  const json c = json::parse(printed.out);
  EXPECT_EQ(c["planner"]["profile"], "paper");
  EXPECT_EQ(c["planner"]["tilt_max_deg"], 20.0);  // the flag over the file
  EXPECT_EQ(c["planner"]["yaw_mode"], "aware");
  EXPECT_EQ(c["planner"]["sampling_attitude"], "body");  // the paper's
  EXPECT_EQ(c["flown"]["z_floor"], 0.6);  // the worlds' floor
  EXPECT_EQ(c["flown"]["candidates"], 150);
  const auto defaults = Sim("--print-config");
  ASSERT_EQ(defaults.exit_code, 0) << defaults.err;
  const json d = json::parse(defaults.out);
  EXPECT_EQ(d["planner"]["profile"], "flight");
  EXPECT_EQ(d["flown"]["candidates"], 3000);
  // A file with an unknown option, a bad value or a seed names it, with the file.
  for (const auto& [text, field] : std::vector<std::pair<std::string, std::string>>{
           {R"({"tilt": 30})", "planner.tilt: unknown field"},
           {R"({"rest_clearance": -1})", "planner.rest_clearance"},
           {R"({"seed": 4})", "planner.seed: the simulator derives"},
           {R"([1, 2])", "expected a planner object"}}) {
    testing::WriteFile(file, text);
    const auto r = Sim("--planner '" + file.string() + "' --out '" + (dir_.path() / "bad").string() + "'");
    EXPECT_EQ(r.exit_code, 2) << text << ": " << r.err;
    EXPECT_NE(r.err.find(field), std::string::npos) << text << ": " << r.err;
    EXPECT_NE(r.err.find("--planner"), std::string::npos) << text << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
}

TEST_F(SimCommand, RejectsBadOptionsWithExitTwo) {
  const std::string out = " --out '" + (dir_.path() / "x").string() + "'";
  for (const auto& [args, field] : std::vector<std::pair<std::string, std::string>>{
           {"--world mars" + out, "world"},
           {"--planner clever" + out, "--planner"},
           {"--runs 0" + out, "--runs"},
           {"--world plane", "--out"},
           {"--depth-sensor kinect" + out, "--depth-sensor"},
           {"--latency-frames 16" + out, "--latency-frames"},
           {"--latency-frames -1" + out, "--latency-frames"},
           {"--vehicle drone" + out, "--vehicle"},
           {"--vio-map perfect" + out, "--vio-map"},
           {"--faults 'vio_jump:m=-1'" + out, "--faults: vio_jump.m: must be >= 0, got -1"},
           {"--faults 'gust;bogus'" + out, "--faults: \"bogus\": unknown fault class"},
           {"--faults 'depth_drop:p=0.1,burst=0'" + out, "--faults: depth_drop.burst:"},
           {"--backend gpu" + out, "--backend"},
           {"--budget-ms 0" + out, "--budget-ms"},
           {"--budget-ms nan" + out, "--budget-ms"},
           {"--budget-ms 40 --candidates 100" + out, "--budget-ms"},
           {"--yaw-mode sideways" + out, "--yaw-mode"},
           {"--yaw-mode aware --yaw-spread 4" + out, "--yaw-spread"},
           {"--v-max 0" + out, "--v-max"},
           {"--v-max nan" + out, "--v-max"},
           {"--sampling-attitude gimbal" + out, "--sampling-attitude"},
           {"--altitude-band -1" + out, "--altitude-band"},
           {"--rest-clearance -0.5" + out, "--rest-clearance"},
           {"--rescue-candidates 2000" + out, "--rescue-candidates"},
           {"--tilt-max-deg 0" + out, "--tilt-max-deg"},
           {"--tilt-max-deg 95" + out, "--tilt-max-deg"},
           {"--tilt-max-deg nan" + out, "--tilt-max-deg"},
           {"--k-perc -1" + out, "--k-perc"},
           {"--profile race" + out, "--profile"},
           {"--planner nowhere.json" + out, "--planner"},
           {"--yaw-rate-max 50" + out, "--yaw-rate-max"},  // more than w_max
           {"--depth-range 4,2" + out, "--depth-range"},
           {"--depth-range 4" + out, "--depth-range"},
           {"--way-out maybe" + out, "--way-out"},
           {"--z-floor low" + out, "--z-floor"},
           {"--compare --k-perc 10" + out, "--k-perc"}}) {
    const auto r = Sim(args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << args;
    EXPECT_NE(r.err.find(field), std::string::npos) << args << ": " << r.err;
  }
}

// Budget mode in the closed loop: each frame planned to a wall-clock budget (what a robot
// runs), not to a fixed candidate count.
TEST_F(SimCommand, FliesInBudgetMode) {
  const auto out = dir_.path() / "budget";
  const auto r = Sim("--world plane --runs 1 --seed 2 --budget-ms 40 --max-duration-s 4 --out '" + out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json metrics = json::parse(testing::ReadFile(out / "metrics.json"));
  ASSERT_EQ(metrics["runs"].size(), 1u);
  EXPECT_GT(metrics["runs"][0]["frames"].get<int>(), 10);
  EXPECT_EQ(metrics["summary"]["collisions"], 0);
}

}  // namespace
}  // namespace paplan
