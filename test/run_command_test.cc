// `paplan run`: the streaming planner (SPEC §9, tools/run_command.cc): one output line per
// input frame, warm across frames, bad frames named by line and field, and the real kitchen
// sequence with its recorded poses.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "paplan/core/camera.h"
#include "paplan/core/trajectory.h"
#include "testing/real_frames.h"
#include "testing/run_command.h"

namespace paplan {
namespace {

using nlohmann::json;

std::vector<json> Lines(const std::string& out) {
  std::vector<json> lines;
  std::istringstream in(out);
  std::string line;
  while (std::getline(in, line)) lines.push_back(json::parse(line));
  return lines;
}

std::string Jsonl(const std::vector<json>& frames) {
  std::string s;
  for (const json& f : frames) s += f.dump() + "\n";
  return s;
}

// The scene of plan_command_test: 160×120 (f = 96.66), a wall at 8 m, a pillar at 3 m.
void WriteDepth(const std::filesystem::path& path) {
  cv::Mat m(120, 160, CV_16UC1, cv::Scalar(8000));
  for (int v = 0; v < 120; ++v)
    for (int u = 60; u < 80; ++u) m.at<std::uint16_t>(v, u) = 3000;
  cv::imwrite(path.string(), m);
}

// Frame k of a flight along +x at 0.5 m/s, captured every 1/15 s; only the first frame carries
// the planner and the camera.
json Frame(int k) {
  json features = json::array();
  for (int i = 0; i < 80; ++i) features.push_back({8.0, -3.0 + 0.4 * (i % 16), 0.2 + 0.5 * (i / 16)});
  const double t = k / 15.0;
  json f{{"t", t},
         {"depth", {{"path", "depth.png"}}},
         {"state", {{"p", {0.5 * t, 0, 1.5}}, {"v", {0.5, 0, 0}}, {"a", {0, 0, 0}}, {"yaw", 0.0}}},
         {"goal", {10, 0, 1.5}},
         {"features", features}};
  if (k == 0) {
    f["camera"] = {{"fx", 96.66}, {"fy", 96.66}, {"cx", 80}, {"cy", 60}, {"width", 160}, {"height", 120}};
    f["planner"] = {{"candidates", 300}, {"seed", 7}, {"invalid_depth", "max_range"}};
  }
  return f;
}

class RunCommand : public ::testing::Test {
 protected:
  void SetUp() override { WriteDepth(dir_.path() / "depth.png"); }
  // `paplan run FILE` on the frames written as JSON lines to dir/frames.jsonl.
  testing::CommandResult Run(const std::vector<json>& frames, const std::string& extra = "") {
    const auto path = dir_.path() / "frames.jsonl";
    testing::WriteFile(path, Jsonl(frames));
    return testing::RunCommand(std::string(PAPLAN_BINARY) + " run '" + path.string() + "' " + extra, dir_.path());
  }
  std::vector<json> Frames(int n) {
    std::vector<json> f;
    for (int k = 0; k < n; ++k) f.push_back(Frame(k));
    return f;
  }
  testing::TempDir dir_;
};

TEST_F(RunCommand, PrintsOneLinePerFrameWithTheTimeAndTheRecedingHorizonStatus) {
  const auto r = Run(Frames(4), "--threads 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<json> lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 4u) << r.out;
  for (int k = 0; k < 4; ++k) {
    const json& l = lines[k];
    EXPECT_DOUBLE_EQ(l["t"].get<double>(), k / 15.0);
    EXPECT_EQ(l["status"], "ok") << l.dump();
    ASSERT_TRUE(l["best"].is_object()) << l.dump();
    const json& c = l["counters"];
    EXPECT_EQ(c["generated"], 300);
    EXPECT_EQ(c["generated"].get<long long>(), c["pruned"].get<long long>() + c["infeasible"].get<long long>() +
                                                   c["colliding"].get<long long>() +
                                                   c["perception_degenerate"].get<long long>() +
                                                   c["evaluated"].get<long long>());
    EXPECT_TRUE(l["backend"].is_string());
    // The incumbent is the trajectory flown after the step: the new one when it switched.
    ASSERT_TRUE(l["incumbent"].is_object());
    if (l["switched"].get<bool>()) {
      EXPECT_EQ(l["step"], "new_plan");
      EXPECT_DOUBLE_EQ(l["incumbent"]["t_start"].get<double>(), k / 15.0);
      EXPECT_EQ(l["incumbent"]["pf"], l["best"]["pf"]);
    } else {
      EXPECT_EQ(l["step"], "incumbent_kept");
      EXPECT_LT(l["incumbent"]["t_start"].get<double>(), k / 15.0);
    }
  }
  EXPECT_EQ(lines[0]["step"], "new_plan");  // nothing to keep on the first frame
}

// Under yaw_mode aware the stream carries the yaw a vehicle must fly: every `best` and
// `incumbent` has yaw0, yaw_rate0, yaw_acc0 and yaw_end; the first plan starts at rest in yaw;
// under the default goal rule the keys are absent (the yaw follows from the trajectory).
TEST_F(RunCommand, UnderTheAwareYawTheStreamCarriesTheYawToFly) {
  std::vector<json> frames = Frames(4);
  frames[0]["planner"]["yaw_mode"] = "aware";
  const auto r = Run(frames);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<json> lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 4u) << r.out;
  for (const json& l : lines) {
    ASSERT_EQ(l["status"], "ok") << l.dump();
    for (const char* key : {"yaw0", "yaw_rate0", "yaw_acc0", "yaw_end"}) {
      EXPECT_TRUE(l["best"][key].is_number()) << key << ": " << l.dump();
      EXPECT_TRUE(l["incumbent"][key].is_number()) << key << ": " << l.dump();
    }
    // The end yaw is within yaw_spread (0.3 rad) of facing the goal (10, 0) from the end point.
    const json& pf = l["best"]["pf"];
    const double facing = std::atan2(0.0 - pf[1].get<double>(), 10.0 - pf[0].get<double>());
    EXPECT_LE(std::fabs(std::remainder(l["best"]["yaw_end"].get<double>() - facing, 2 * M_PI)), 0.3 + 1e-12);
  }
  EXPECT_EQ(lines[0]["best"]["yaw_rate0"], 0.0);
  std::vector<json> goal_rule = Frames(1);
  goal_rule[0]["planner"]["yaw_mode"] = "goal";
  const auto g = Run(goal_rule);
  ASSERT_EQ(g.exit_code, 0) << g.err;
  EXPECT_FALSE(Lines(g.out)[0]["best"].contains("yaw_end")) << g.out;
}

TEST_F(RunCommand, ReadsStdinWithDepthPathsRelativeToTheWorkingDirectoryAndMatchesTheFile) {
  testing::WriteFile(dir_.path() / "stream.jsonl", Jsonl(Frames(3)));
  const auto piped = testing::RunCommand("sh -c \"cd '" + dir_.path().string() + "' && " + PAPLAN_BINARY +
                                             " run --threads 1 < stream.jsonl\"",
                                         dir_.path());
  ASSERT_EQ(piped.exit_code, 0) << piped.err;
  const auto file = Run(Frames(3), "--threads 2");
  ASSERT_EQ(file.exit_code, 0) << file.err;
  const std::vector<json> a = Lines(piped.out), b = Lines(file.out);
  ASSERT_EQ(a.size(), 3u);
  ASSERT_EQ(b.size(), 3u);
  // Deterministic mode: the same choices and counts for any thread count.
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(a[k]["best"], b[k]["best"]) << k;
    EXPECT_EQ(a[k]["step"], b[k]["step"]) << k;
    EXPECT_EQ(a[k]["counters"]["evaluated"], b[k]["counters"]["evaluated"]) << k;
  }
}

TEST_F(RunCommand, ABadLaterFrameGetsAnErrorLineNamingTheFieldAndTheStreamGoesOn) {
  std::vector<json> frames = Frames(4);
  frames[1]["state"].erase("v");
  frames[2]["planner"] = {{"candidates", 300}, {"seed", 7}, {"invalid_depth", "occupied"}};
  const auto r = Run(frames);
  EXPECT_EQ(r.exit_code, 2);
  const std::vector<json> lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 4u) << r.out;  // the earlier and the later lines are all written
  EXPECT_EQ(lines[0]["status"], "ok");
  EXPECT_EQ(lines[1]["status"], "error");
  EXPECT_DOUBLE_EQ(lines[1]["t"].get<double>(), 1 / 15.0);
  EXPECT_EQ(lines[1]["error"], "state.v: missing required field");
  EXPECT_EQ(lines[2]["status"], "error");
  EXPECT_EQ(lines[2]["error"].get<std::string>().rfind("planner.invalid_depth: differs from the first frame's", 0), 0u)
      << lines[2];
  EXPECT_EQ(lines[3]["status"], "ok");
  EXPECT_NE(r.err.find("frames.jsonl:2: state.v: missing required field\n"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("frames.jsonl:3: planner.invalid_depth:"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 2) << r.err;
}

TEST_F(RunCommand, InvalidJsonAndADecreasingTimeNameTheLine) {
  const auto path = dir_.path() / "frames.jsonl";
  json late = Frame(1), early = Frame(2);
  early["t"] = 0.01;
  testing::WriteFile(path, Frame(0).dump() + "\n\n{\"t\": 1, \n" + late.dump() + "\n" + early.dump() + "\n");
  const auto r = testing::RunCommand(std::string(PAPLAN_BINARY) + " run '" + path.string() + "'", dir_.path());
  EXPECT_EQ(r.exit_code, 2);
  const std::vector<json> lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 4u) << r.out;  // the blank line 2 is skipped, and still counted
  EXPECT_EQ(lines[1]["status"], "error");
  EXPECT_TRUE(lines[1]["t"].is_null());
  EXPECT_EQ(lines[2]["status"], "ok");
  // A time going backwards is a fault of the stream: the frame is rejected, not an input error.
  EXPECT_EQ(lines[3]["status"], "rejected");
  EXPECT_EQ(lines[3]["step"], "rejected");
  EXPECT_EQ(lines[3]["error"].get<std::string>().rfind("t: 0.01 s is before the last planned frame's", 0), 0u)
      << lines[3];
  EXPECT_NE(r.err.find("frames.jsonl:3: invalid JSON"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("frames.jsonl:5: t: 0.01 s is before"), std::string::npos) << r.err;
}

// The faults of a stream (docs/safety.md, "Faults in flight"): each gets the contract's
// answer and its line says so; the stream goes on, and none is an input error (exit 0).
TEST_F(RunCommand, StreamFaultsGetTheContractsAnswerOnTheirLine) {
  std::vector<json> frames = Frames(4);
  // The state jumps 0.25 m sideways off the trajectory being flown.
  json jumped = Frame(4);
  jumped["state"]["p"][1] = 0.25;
  frames.push_back(jumped);
  // A repeated t, then a time going backwards: rejected, and the session is as before.
  json repeated = Frame(5);
  repeated["t"] = jumped["t"];
  json backwards = Frame(6);
  backwards["t"] = 0.05;
  frames.push_back(repeated);
  frames.push_back(backwards);
  // A gap of 1 s.
  frames.push_back(Frame(20));
  // An all-zero depth image (every pixel invalid): a blind frame.
  cv::imwrite((dir_.path() / "zero.png").string(), cv::Mat(120, 160, CV_16UC1, cv::Scalar(0)));
  json blind = Frame(21);
  blind["depth"]["path"] = "zero.png";
  frames.push_back(blind);
  // The estimator says it is lost.
  json lost = Frame(22);
  lost["vio"] = {{"lost", true}};
  frames.push_back(lost);
  const auto r = Run(frames);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const std::vector<json> lines = Lines(r.out);
  ASSERT_EQ(lines.size(), frames.size()) << r.out;
  for (int k = 0; k < 4; ++k) EXPECT_FALSE(lines[k]["faults"]["gap"].get<bool>()) << k;
  // Off track: the rest is re-planned from the new state (or a new plan starts there).
  EXPECT_TRUE(lines[4]["faults"]["off_track"].get<bool>()) << lines[4]["faults"];
  EXPECT_GT(lines[4]["faults"]["track_error_m"].get<double>(), 0.2);
  ASSERT_TRUE(lines[4]["incumbent"].is_object());
  EXPECT_TRUE(lines[4]["switched"].get<bool>());
  EXPECT_NEAR(lines[4]["incumbent"]["p0"][1].get<double>(), 0.25, 1e-9) << lines[4]["incumbent"];
  EXPECT_EQ(lines[4]["incumbent"]["t_start"], lines[4]["t"]);
  EXPECT_EQ(lines[5]["status"], "rejected");
  EXPECT_NE(lines[5]["error"].get<std::string>().find("the same as the last planned frame's"), std::string::npos);
  EXPECT_EQ(lines[6]["status"], "rejected");
  EXPECT_NE(r.err.find("frames.jsonl:6: t:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("frames.jsonl:7: t:"), std::string::npos) << r.err;
  // The gap is measured from the last planned frame (t 4/15), not from the rejected ones.
  EXPECT_TRUE(lines[7]["faults"]["gap"].get<bool>()) << lines[7]["faults"];
  EXPECT_NEAR(lines[7]["faults"]["gap_s"].get<double>(), 20.0 / 15 - 4.0 / 15, 1e-9);
  EXPECT_NE(lines[7]["status"], "rejected");
  // Blind: fewer valid pixels than min_valid_depth; its holes are obstacles at 0.5 m, so
  // nothing of the frame's own is free (under the max_range policy it would all be free).
  EXPECT_TRUE(lines[8]["faults"]["depth_blind"].get<bool>());
  EXPECT_EQ(lines[8]["faults"]["depth_valid"].get<double>(), 0.0);
  EXPECT_EQ(lines[8]["counters"]["evaluated"].get<long long>(), 0) << lines[8]["counters"];
  // Lost: no search, the gentlest verified stop (or the incumbent kept, which ends at rest).
  EXPECT_TRUE(lines[9]["faults"]["vio_lost"].get<bool>());
  EXPECT_EQ(lines[9]["status"], "holding");
  EXPECT_EQ(lines[9]["counters"]["generated"].get<long long>(), 0);
  ASSERT_TRUE(lines[9]["incumbent"].is_object());
}

TEST_F(RunCommand, ABadFirstFrameEndsTheRunWithExit2AndNoOutput) {
  std::vector<json> frames = Frames(2);
  frames[0]["planner"]["radius_plan"] = 0.1;  // below radius_true
  const auto r = Run(frames);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find("frames.jsonl:1: planner.radius_plan"), std::string::npos) << r.err;

  frames = Frames(2);
  frames[0].erase("t");
  const auto no_t = Run(frames);
  EXPECT_EQ(no_t.exit_code, 2);
  EXPECT_NE(no_t.err.find("frames.jsonl:1: t: missing required field"), std::string::npos) << no_t.err;

  const auto missing = testing::RunCommand(std::string(PAPLAN_BINARY) + " run '" + (dir_.path() / "nope.jsonl").string() + "'",
                                           dir_.path());
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("nope.jsonl: cannot open file"), std::string::npos) << missing.err;
}

TEST_F(RunCommand, TakesADirectoryOfFramesInNameOrder) {
  const auto frames_dir = dir_.path() / "frames";
  std::filesystem::create_directory(frames_dir);
  WriteDepth(frames_dir / "depth.png");
  // Written in reverse, read in name order; the second file has no `t` (k / 15 s).
  json second = Frame(1);
  second.erase("t");
  testing::WriteFile(frames_dir / "b.json", second.dump());
  testing::WriteFile(frames_dir / "a.json", Frame(0).dump());
  testing::WriteFile(frames_dir / "notes.txt", "not a frame");
  const auto r = testing::RunCommand(std::string(PAPLAN_BINARY) + " run '" + frames_dir.string() + "'", dir_.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<json> lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 2u) << r.out;
  EXPECT_DOUBLE_EQ(lines[0]["t"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(lines[1]["t"].get<double>(), 1 / 15.0);
  EXPECT_EQ(lines[0]["step"], "new_plan");
}

// The README's `paplan run` example, as written there (the block after "### `paplan run ...`").
TEST(RunCommandReadme, TheExampleRuns) {
  const std::string readme = testing::ReadFile(std::filesystem::path(PAPLAN_SOURCE_DIR) / "README.md");
  const auto section = readme.find("### `paplan run ");
  ASSERT_NE(section, std::string::npos) << "README.md has no ### `paplan run ...` section";
  const auto begin = readme.find("```sh\n", section);
  ASSERT_NE(begin, std::string::npos);
  const auto end = readme.find("```", begin + 6);
  const std::string script = readme.substr(begin + 6, end - begin - 6);
  testing::TempDir dir;
  testing::WriteFile(dir.path() / "example.sh", "set -e\n" + script);
  const std::string bin_dir = std::filesystem::path(PAPLAN_BINARY).parent_path().string();
  const auto r = testing::RunCommand("cd '" + dir.path().string() + "' && PATH='" + bin_dir + "':\"$PATH\" sh example.sh",
                                     dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err << "\n" << script;
  const std::vector<json> lines = Lines(r.out);
  ASSERT_GE(lines.size(), 2u) << r.out;
  for (const json& l : lines) EXPECT_EQ(l["status"], "ok") << l.dump();
}

// --- the real kitchen sequence ------------------------------------------------------------

// The stream of the 50 real frames with their recorded poses (testing::LoadKitchenSequence), the
// goal 5 m ahead of the first camera, in `planner`'s mode.
std::vector<json> KitchenStream(const json& planner) {
  const core::Camera cam = testing::RealFrameCamera();
  const testing::KitchenSequence seq = testing::LoadKitchenSequence();
  std::vector<json> frames;
  for (const testing::KitchenFrame& k : seq.frames) {
    json features = json::array();
    for (const core::Vec3& x : k.features) features.push_back({x.x(), x.y(), x.z()});
    char name[64];
    std::snprintf(name, sizeof name, "frame-%06d.depth.png", k.index);
    json rows = json::array();
    for (int r = 0; r < 3; ++r) rows.push_back({k.R_WB(r, 0), k.R_WB(r, 1), k.R_WB(r, 2)});
    json f{{"t", k.t},
           {"depth", {{"path", (testing::RealFramesDir() / name).string()}, {"scale_m", 0.001}}},
           {"state", {{"p", {k.p.x(), k.p.y(), k.p.z()}}, {"v", {k.v.x(), k.v.y(), k.v.z()}}, {"a", {0, 0, 0}}, {"R_WB", rows}}},
           {"goal", {seq.goal.x(), seq.goal.y(), seq.goal.z()}},
           {"features", features}};
    if (frames.empty()) {
      f["camera"] = {{"fx", cam.fx}, {"fy", cam.fy}, {"cx", cam.cx}, {"cy", cam.cy}, {"width", cam.width}, {"height", cam.height}};
      f["planner"] = planner;
    }
    frames.push_back(std::move(f));
  }
  return frames;
}

// The frame benchmark's real-frame settings (bench/frame_planner_bench.cc), in `mode`.
json KitchenPlanner(const json& mode) {
  json p{{"threads", 2}, {"prune", false}, {"radius_plan", 0.26}, {"invalid_depth", "max_range"}};
  p.update(mode);
  return p;
}

// `paplan run` on the stream; one parsed line per frame, each echoing its frame's t, with no
// error and counters that add up.
std::vector<json> RunKitchen(const std::vector<json>& frames) {
  testing::TempDir dir;
  testing::WriteFile(dir.path() / "kitchen.jsonl", Jsonl(frames));
  // PAPLAN_KITCHEN_STREAM=FILE also writes the stream there, to run `paplan run FILE` by hand.
  if (const char* keep = std::getenv("PAPLAN_KITCHEN_STREAM")) testing::WriteFile(keep, Jsonl(frames));
  const auto r = testing::RunCommand(std::string(PAPLAN_BINARY) + " run '" + (dir.path() / "kitchen.jsonl").string() + "'",
                                     dir.path());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  // The poses are orthonormal to ~1.5e-4: projected, with one note for the whole run.
  EXPECT_LE(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  const std::vector<json> lines = Lines(r.out);
  EXPECT_EQ(lines.size(), frames.size()) << r.err;
  for (std::size_t k = 0; k < lines.size() && k < frames.size(); ++k) {
    const json& l = lines[k];
    EXPECT_EQ(l["t"], frames[k]["t"]) << k;
    EXPECT_NE(l["status"], "error") << k << ": " << l.dump();
    const json& c = l["counters"];
    EXPECT_EQ(c["generated"].get<long long>(), c["pruned"].get<long long>() + c["infeasible"].get<long long>() +
                                                   c["colliding"].get<long long>() +
                                                   c["perception_degenerate"].get<long long>() +
                                                   c["evaluated"].get<long long>());
    if (l["status"] == "ok") {
      // A new plan, the kept incumbent, or a stop when neither verifies and the frame sees an
      // obstacle on the incumbent's rest (planner.h); each is a verified trajectory to fly.
      // The recorded vehicle does not fly the plans: a kept rest whose start has drifted off
      // the recorded state is re-planned from it ("rebased").
      EXPECT_TRUE(l["step"] == "new_plan" || l["step"] == "incumbent_kept" || l["step"] == "braking" ||
                  l["step"] == "rebased")
          << k << ": " << l["step"];
      EXPECT_TRUE(l["incumbent"].is_object()) << k;
      // Whatever was kept, the trajectory to fly starts at the frame's state, within the
      // off-track tolerance (0.15 m, 0.5 m/s): the contract of every published plan.
      if (l["incumbent"].is_object()) {
        const json& inc = l["incumbent"];
        const auto vec = [](const json& a) { return core::Vec3(a[0].get<double>(), a[1].get<double>(), a[2].get<double>()); };
        const core::Trajectory traj =
            core::Trajectory::MinJerk(vec(inc["p0"]), vec(inc["v0"]), vec(inc["a0"]), vec(inc["pf"]), inc["T"].get<double>());
        const double tau = std::clamp(l["t"].get<double>() - inc["t_start"].get<double>(), 0.0, inc["T"].get<double>());
        EXPECT_LE((traj.Position(tau) - vec(frames[k]["state"]["p"])).norm(), 0.15 + 1e-9) << k;
        EXPECT_LE((traj.Velocity(tau) - vec(frames[k]["state"]["v"])).norm(), 0.5 + 1e-9) << k;
      }
      if (l["step"] == "braking") {
        EXPECT_TRUE(l["switched"].get<bool>()) << k;
        EXPECT_EQ(l["incumbent"]["t_start"], l["t"]) << k;
      }
    } else {
      EXPECT_EQ(l["status"], "no_solution") << k;
    }
  }
  return lines;
}

struct KitchenFigures {
  int planned = 0, first_planned = -1, switches = 0;
  double evaluated_per_warm_frame = 0.0;  // the frames after the first (which allocates the mesh)
};
KitchenFigures Figures(const std::vector<json>& lines) {
  KitchenFigures f;
  long long warm = 0;
  for (std::size_t k = 0; k < lines.size(); ++k) {
    if (lines[k]["status"] == "ok") {
      ++f.planned;
      if (f.first_planned < 0) f.first_planned = static_cast<int>(k);
    }
    f.switches += lines[k]["switched"].get<bool>();
    if (k > 0) warm += lines[k]["counters"]["evaluated"].get<long long>();
  }
  if (lines.size() > 1) f.evaluated_per_warm_frame = static_cast<double>(warm) / static_cast<double>(lines.size() - 1);
  return f;
}

// Budget mode (60 ms, 2 threads), as BM_Frame_RealFrames_NoPrune: what a frame gets depends on
// the machine's speed and load, so beyond the contract above this prints the figures that
// docs/results/throughput.md compares with the benchmark.
TEST(RunCommandKitchen, StreamsTheRealSequenceInBudgetMode) {
  if (!testing::HaveRealFrames()) GTEST_SKIP() << "no real frames at " << testing::RealFramesDir();
  const std::vector<json> frames = KitchenStream(KitchenPlanner({{"budget_ms", 60}}));
  ASSERT_EQ(frames.size(), 50u);
  const std::vector<json> lines = RunKitchen(frames);
  ASSERT_EQ(lines.size(), frames.size());
  const KitchenFigures f = Figures(lines);
  std::printf("kitchen stream, budget mode: %zu frames, %d planned (first at frame %d), %d switches, "
              "evaluated per warm frame %.1f\n",
              lines.size(), f.planned, f.first_planned, f.switches, f.evaluated_per_warm_frame);
  RecordProperty("planned", f.planned);
}

// Deterministic mode (3000 candidates a frame): independent of the machine. The first frame
// (150) has no collision-free candidate among them (the camera faces the counter at arm's
// length); from the first plan on, every frame flies a verified trajectory, new or kept. The
// paper profile: the camera is handheld and does not follow the plan, and under the flight
// profile's aware yaw rule frame 2's incumbent (planned to turn) no longer verifies from where
// the camera went instead (no_solution, SPEC §7); conformance_test streams these frames under
// the flight profile.
TEST(RunCommandKitchen, PlansEveryFrameFromTheFirstPlanOnInDeterministicMode) {
  if (!testing::HaveRealFrames()) GTEST_SKIP() << "no real frames at " << testing::RealFramesDir();
  const std::vector<json> frames =
      KitchenStream(KitchenPlanner({{"candidates", 3000}, {"seed", 1}, {"profile", "paper"}}));
  ASSERT_EQ(frames.size(), 50u);
  const std::vector<json> lines = RunKitchen(frames);
  ASSERT_EQ(lines.size(), frames.size());
  const KitchenFigures f = Figures(lines);
  std::printf("kitchen stream, deterministic mode: %d planned (first at frame %d), %d switches, evaluated per warm "
              "frame %.1f\n",
              f.planned, f.first_planned, f.switches, f.evaluated_per_warm_frame);
  ASSERT_GE(f.first_planned, 0);
  EXPECT_LE(f.first_planned, 5);
  for (std::size_t k = static_cast<std::size_t>(f.first_planned); k < lines.size(); ++k)
    EXPECT_EQ(lines[k]["status"], "ok") << k << ": " << lines[k].dump();
  for (const json& l : lines) EXPECT_EQ(l["counters"]["generated"], 3000);
  EXPECT_GT(f.switches, 1);                      // it replans ...
  EXPECT_LT(f.switches, f.planned);              // ... and keeps what is still better (warm)
}

}  // namespace
}  // namespace paplan
