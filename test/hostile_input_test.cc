// Hostile input to the `paplan` CLI: every extreme a user can give is bad input (exit 2, one
// stderr line naming the field, nothing on stdout) or, inside the limits of limits.h, a run that
// keeps its deadline. Each case must finish within 2 s of CPU and 1 GB (SPEC §9;
// docs/decisions.md "Limits").
#include <gtest/gtest.h>

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "paplan/core/frame.h"
#include "paplan/core/limits.h"
#include "paplan/kernels/perception_engine.h"
#include "paplan/scheduler/planner_session.h"
#include "testing/fake_clock.h"
#include "testing/run_command.h"
#include "testing/sanitized.h"

namespace paplan {
namespace {

using nlohmann::json;
namespace limits = core::limits;

using testing::kSlowBuild;

// The limit is on the command's CPU time (user + system, from the kernel's accounting of waited-for
// children), so that a loaded machine does not fail it; the wall time is printed. A sanitizer
// build, or one under the emulator, runs several times slower; its limit grows accordingly.
constexpr double kSecondsPerCase = kSlowBuild ? 20.0 : 2.0;

double ChildCpuSeconds(long* max_rss_kb) {
  rusage u{};
  getrusage(RUSAGE_CHILDREN, &u);
  *max_rss_kb = u.ru_maxrss;  // the largest child so far (a bound on the latest)
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
// ASan's shadow memory and quarantine add to the resident set.
constexpr long kMaxRssKb = testing::kSanitized ? 4L << 20 : 1L << 20;  // 1 GB

// An open 160×120 scene: a wall 15 m ahead (f = 96.66, the RAPPIDS planning camera).
void WriteDepth(const std::filesystem::path& path) {
  ASSERT_TRUE(cv::imwrite(path.string(), cv::Mat(120, 160, CV_16UC1, cv::Scalar(15000))));
}

json Camera() {
  return {{"fx", 96.66}, {"fy", 96.66}, {"cx", 80}, {"cy", 60}, {"width", 160}, {"height", 120}};
}

// n features on the wall ahead, all in view from the start.
json Features(int n) {
  json f = json::array();
  for (int i = 0; i < n; ++i) f.push_back({15.0, -5.0 + 10.0 * (i % 40) / 40.0, 0.2 + 3.0 * (i / 40) / 25.0});
  return f;
}

json Frame() {
  return json{{"depth", {{"path", "depth.png"}, {"scale_m", 0.001}}},
              {"camera", Camera()},
              {"state", {{"p", {0, 0, 1.5}}, {"v", {0.5, 0, 0}}, {"a", {0, 0, 0}}, {"yaw", 0.0}}},
              {"goal", {10, 0, 1.5}},
              {"features", Features(80)},
              {"planner", {{"candidates", 100}, {"seed", 7}, {"invalid_depth", "max_range"}}}};
}

json Scenario() {
  json c = Camera();
  c["exposure_s"] = 0.008;
  return json{{"camera", c},
              {"goal", {10, 0, 1}},
              {"features", Features(80)},
              {"candidates", json::array({json{{"p0", {0, 0, 1}}, {"pf", {3, 0.5, 1}}, {"T", 2.0}}})}};
}

// The big-endian CRC-32 of a PNG chunk (type and data).
std::uint32_t Crc32(const std::string& bytes) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (unsigned char b : bytes) {
    c ^= b;
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return c ^ 0xFFFFFFFFu;
}

std::string Be32(std::uint32_t v) {
  return {static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8), static_cast<char>(v)};
}

// A PNG that declares width × height 16-bit greyscale pixels, followed by `tail` bytes of
// compressed zeros (a real 30000×30000 image of zeros compresses to about 1.7 MB).
std::string PngDeclaring(std::uint32_t width, std::uint32_t height, std::size_t tail) {
  const std::string ihdr = "IHDR" + Be32(width) + Be32(height) + std::string("\x10\x00\x00\x00\x00", 5);
  std::string png = "\x89PNG\r\n\x1a\n";
  png += Be32(13) + ihdr + Be32(Crc32(ihdr));
  const std::string idat = "IDAT" + std::string(tail, '\0');
  png += Be32(static_cast<std::uint32_t>(tail)) + idat + Be32(Crc32(idat));
  return png;
}

class HostileInput : public ::testing::Test {
 protected:
  void SetUp() override { WriteDepth(dir_.path() / "depth.png"); }

  testing::CommandResult Run(const std::string& args) {
    const double cpu0 = ChildCpuSeconds(&max_rss_kb_);
    const auto t0 = std::chrono::steady_clock::now();
    testing::CommandResult r = testing::RunCommand(std::string(PAPLAN_BINARY) + " " + args, dir_.path());
    wall_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    seconds_ = ChildCpuSeconds(&max_rss_kb_) - cpu0;
    return r;
  }
  std::string Write(const std::string& name, const std::string& text) {
    testing::WriteFile(dir_.path() / name, text);
    return "'" + (dir_.path() / name).string() + "'";
  }
  testing::CommandResult Plan(const json& frame, const std::string& extra = "") {
    return Run("plan " + Write("frame.json", frame.dump()) + " " + extra);
  }
  testing::CommandResult Cost(const json& scenario) { return Run("cost " + Write("scenario.json", scenario.dump())); }

  // Exit 2, nothing on stdout, exactly one stderr line that names the field; in time and memory.
  void ExpectBadInput(const testing::CommandResult& r, const std::string& field) {
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out.substr(0, 200);
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find(field), std::string::npos) << "expected " << field << " in: " << r.err;
    ExpectBounded();
    std::printf("  %-28s exit %d, CPU %.3f s, wall %.3f s: %s", field.c_str(), r.exit_code, seconds_, wall_seconds_,
                r.err.c_str());
  }
  void ExpectBounded() {
    EXPECT_LT(seconds_, kSecondsPerCase);
    EXPECT_LT(max_rss_kb_, kMaxRssKb);
  }

  testing::TempDir dir_;
  double seconds_ = 0.0;       // CPU time of the last command
  double wall_seconds_ = 0.0;  // its wall time
  long max_rss_kb_ = 0;
};

TEST_F(HostileInput, HugeTrajectoryDurationOrTinySampleStepIsBadInput) {
  json s = Scenario();
  s["candidates"][0]["T"] = 1e8;
  ExpectBadInput(Cost(s), "candidates[0].T");
  s = Scenario();
  s["perception"] = {{"sample_dt", 1e-9}};
  ExpectBadInput(Cost(s), "candidates[0].T");
  json f = Frame();
  f["planner"]["T_range"] = {1.0, 1e8};
  ExpectBadInput(Plan(f), "planner.T_range");
}

TEST_F(HostileInput, SampleStepBelowTheBoundIsBadInput) {
  json f = Frame();
  f["planner"].erase("candidates");
  f["planner"]["budget_ms"] = 100;
  f["planner"]["sample_dt"] = 1e-6;
  ExpectBadInput(Plan(f), "planner.sample_dt");
}

// Budget mode at the most work per candidate the limits allow: T_max / sample_dt samples and the
// largest feature count, every feature in view. `paplan plan` runs it within the CPU and memory
// bounds and evaluates candidates. Whether it keeps its deadline is measured in process, on one
// thread whose CPU clock is the frame's clock (testing::ThreadCpuClock, through
// PlannerSession::set_frame_control): time the OS or the hypervisor gives to other work does not
// pass on it, so what is measured is the planner's own work, whatever the machine's load. The
// frame returns within 1 ms of its budget: the search stops at the first check past its
// deadline (budget less the margin), and the margin covers the unit of work in flight then and
// the safety net. A planner that did not check its deadline inside a candidate's work (one
// candidate here is milliseconds of it) would overrun by that much. (At these limits the unit in
// flight is a perception group of 16 lanes, several milliseconds: the search itself ends up to
// that far past its deadline, printed below, and the margin absorbs it.)
TEST_F(HostileInput, BudgetModeKeepsItsDeadlineAtTheSmallestSampleStep) {
  // The sanitizers (and the emulator) slow the planner 10 to 50 times (Eigen's float64 code
  // most): a 100 ms budget ends before the first candidate's perception cost, so they get 2 s.
  const int budget_ms = kSlowBuild ? 2000 : 100;
  json f = Frame();
  f["planner"].erase("candidates");
  f["planner"]["budget_ms"] = budget_ms;
  f["planner"]["threads"] = 1;
  f["planner"]["T_range"] = {1.0, 4.0};
  f["planner"]["sample_dt"] = 4.0 / limits::kMaxSamplesPerCandidate;
  f["features"] = Features(static_cast<int>(limits::kMaxFeatures));
  const auto r = Plan(f);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json out = json::parse(r.out);
  EXPECT_GT(out["counters"]["evaluated"].get<int>(), 0);
  ExpectBounded();

  const core::Frame frame = core::LoadFrame((dir_.path() / "frame.json").string()).value();
  scheduler::PlannerSession session(frame.planner, kernels::FastestBackend());
  testing::ThreadCpuClock cpu;
  session.set_frame_control({&cpu});
  const double margin_ms = session.margin_ms();
  const scheduler::FrameResult planned = session.Plan(scheduler::FrameDataOf(frame), frame.depth, cpu.now()).value();
  const scheduler::Counters& c = planned.counters;
  // The search ended finalize_ms before the frame did; its deadline was BudgetMs after the start.
  const double past_deadline_ms = c.stage_ms.total_ms - c.finalize_ms - scheduler::BudgetMs(frame.planner, margin_ms);
  std::printf("budget %d ms, sample_dt %g s, %zu features, on the thread's CPU clock: the search ended %.3f ms past "
              "its deadline; total %.2f ms (finalize %.2f ms, overrun %.2f ms), %lld evaluated\n",
              budget_ms, 4.0 / limits::kMaxSamplesPerCandidate, limits::kMaxFeatures, past_deadline_ms,
              c.stage_ms.total_ms, c.finalize_ms, c.overrun_ms, c.evaluated());
  EXPECT_TRUE(c.deadline_hit);
  EXPECT_GT(c.evaluated(), 0);
  EXPECT_GE(past_deadline_ms, 0.0);  // it stops on a reading past the deadline, never before
  if (!kSlowBuild) {
    EXPECT_LE(c.overrun_ms, 1.0);
  }
}

TEST_F(HostileInput, NonFiniteOrHugeMagnitudesAreBadInput) {
  json f = Frame();
  f["state"]["v"] = {1e300, 0, 0};
  ExpectBadInput(Plan(f), "state.v[0]");
  f = Frame();
  f["planner"]["depth_range"] = {1e-6, 1e300};
  ExpectBadInput(Plan(f), "planner.depth_range");
  f = Frame();
  f["state"]["p"] = {0, 0, 1e9};
  ExpectBadInput(Plan(f), "state.p[2]");
  f = Frame();
  f["goal"] = {-1e12, 0, 0};
  ExpectBadInput(Plan(f), "goal[0]");
}

TEST_F(HostileInput, ThreadCountBeyondTheCapIsBadInput) {
  ExpectBadInput(Plan(Frame(), "--threads 2000000000"), "--threads");
  json f = Frame();
  f["planner"]["threads"] = 2000000000;
  ExpectBadInput(Plan(f), "planner.threads");
  ExpectBadInput(Run("sim --out '" + (dir_.path() / "o").string() + "' --threads 2000000000"), "--threads");
}

TEST_F(HostileInput, CandidateCountsAreBounded) {
  ExpectBadInput(Run("verify " + Write("frame.json", Frame().dump()) + " --candidates 1000000000000"), "--candidates");
  ExpectBadInput(Run("demo --png '' --candidates 1000000000000"), "--candidates");
  json f = Frame();
  f["planner"]["candidates"] = 1000000000000;
  ExpectBadInput(Plan(f), "planner.candidates");
}

TEST_F(HostileInput, NumberBeyondDoubleRangeNamesItsField) {
  std::string text = Frame().dump();
  const std::string key = "\"fx\":96.66";
  ASSERT_NE(text.find(key), std::string::npos);
  text.replace(text.find(key), key.size(), "\"fx\":1e400");
  ExpectBadInput(Run("plan " + Write("frame.json", text)), "camera.fx");
  std::string cost = Scenario().dump();
  const std::string t = "\"T\":2.0";
  ASSERT_NE(cost.find(t), std::string::npos);
  cost.replace(cost.find(t), t.size(), "\"T\":-1e999");
  ExpectBadInput(Run("cost " + Write("scenario.json", cost)), "candidates[0].T");
}

TEST_F(HostileInput, HugeImageIsRejectedFromItsHeader) {
  Write("big.png", PngDeclaring(30000, 30000, 1700000));
  json f = Frame();
  f["depth"]["path"] = "big.png";
  ExpectBadInput(Plan(f), "camera.width");
  f["camera"]["width"] = 30000;
  ExpectBadInput(Plan(f), "camera.width");
}

TEST_F(HostileInput, UnboundedOrHugeJsonIsRejectedWhileReading) {
  ExpectBadInput(Run("plan /dev/zero"), "/dev/zero");
  ExpectBadInput(Run("cost /dev/zero"), "/dev/zero");
  // A sparse file larger than the limit: rejected from its size, before it is read.
  const auto big = dir_.path() / "big.json";
  testing::WriteFile(big, "{");
  std::filesystem::resize_file(big, limits::kMaxJsonBytes + 1);
  ExpectBadInput(Run("plan '" + big.string() + "'"), "big.json");
  // Deep nesting.
  ExpectBadInput(Run("cost " + Write("deep.json", std::string(100000, '[') + std::string(100000, ']'))), "nesting");
}

TEST_F(HostileInput, ManyCostCandidatesStreamInBoundedMemory) {
  json s = Scenario();
  s["features"] = Features(20);
  json cands = json::array();
  for (int i = 0; i < 100000; ++i)
    cands.push_back(json{{"p0", {0, 0, 1}}, {"pf", {1.0 + 1e-5 * i, 0.5, 1}}, {"T", 0.1}});
  s["candidates"] = std::move(cands);
  const auto r = Run("cost " + Write("scenario.json", s.dump()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_GT(r.out.size(), 10u);
  EXPECT_EQ(r.out.substr(r.out.size() - 6), "  ]\n}\n");
  std::size_t count = 0;
  for (std::size_t at = r.out.find("\"c_perc\""); at != std::string::npos; at = r.out.find("\"c_perc\"", at + 1)) ++count;
  EXPECT_EQ(count, 100000u);
  std::printf("100000 candidates: CPU %.3f s, wall %.3f s, largest child so far %ld MB\n", seconds_, wall_seconds_,
              max_rss_kb_ / 1024);
  EXPECT_LT(seconds_, 5 * kSecondsPerCase);
  EXPECT_LT(max_rss_kb_, kMaxRssKb);
  s["candidates"] = json::array();
  for (std::size_t i = 0; i <= limits::kMaxCostCandidates; ++i) s["candidates"].push_back(0);
  ExpectBadInput(Cost(s), "candidates");
}

TEST_F(HostileInput, IntegersAreRangeCheckedNeverNarrowed) {
  json f = Frame();
  f["camera"]["width"] = (1ull << 32) + 160;
  ExpectBadInput(Plan(f), "camera.width");
  f = Frame();
  f["planner"]["candidates"] = 1ull << 63;
  ExpectBadInput(Plan(f), "planner.candidates");
  f = Frame();
  f["planner"]["min_visible_features"] = -(1ll << 40);
  ExpectBadInput(Plan(f), "planner.min_visible_features");
}

TEST_F(HostileInput, DuplicateKeysAreBadInput) {
  std::string text = Frame().dump();
  text.replace(text.find("\"seed\":7"), 8, "\"seed\":7,\"seed\":8");
  ExpectBadInput(Run("plan " + Write("frame.json", text)), "planner.seed");
  std::string cost = Scenario().dump();
  cost.replace(cost.find("\"T\":2.0"), 7, "\"T\":2.0,\"T\":1.0");
  ExpectBadInput(Run("cost " + Write("scenario.json", cost)), "candidates[0].T");
}

TEST_F(HostileInput, CorruptPngGivesExactlyOneLine) {
  std::string png = testing::ReadFile(dir_.path() / "depth.png");
  ASSERT_GT(png.size(), 60u);
  for (std::size_t i = 41; i < png.size() - 12; i += 7) png[i] = static_cast<char>(png[i] ^ 0x5A);
  Write("corrupt.png", png);
  json f = Frame();
  f["depth"]["path"] = "corrupt.png";
  ExpectBadInput(Plan(f), "depth.path");
  Write("truncated.png", testing::ReadFile(dir_.path() / "depth.png").substr(0, 60));
  f["depth"]["path"] = "truncated.png";
  ExpectBadInput(Plan(f), "depth.path");
}

TEST_F(HostileInput, SimOutputFolderIsCheckedBeforeTheFirstFlight) {
  const std::string file = Write("a_file", "x");
  ExpectBadInput(Run("sim --runs 1 --out " + file), "--out");
  ExpectBadInput(Run("sim --runs 1 --out '" + (dir_.path() / "a_file" / "sub").string() + "'"), "--out");
  ExpectBadInput(Run("sim --runs 1 --out /proc/paplan_cannot_create"), "--out");
}

TEST_F(HostileInput, SimNumbersMustBeFiniteAndInRange) {
  const std::string out = " --out '" + (dir_.path() / "o").string() + "'";
  ExpectBadInput(Run("sim --exposure-ms nan" + out), "--exposure-ms");
  ExpectBadInput(Run("sim --exposure-ms -5" + out), "--exposure-ms");
  ExpectBadInput(Run("sim --exposure-ms inf" + out), "--exposure-ms");
  ExpectBadInput(Run("sim --max-duration-s nan" + out), "--max-duration-s");
  ExpectBadInput(Run("sim --max-duration-s 0" + out), "--max-duration-s");
  ExpectBadInput(Run("sim --runs 0" + out), "--runs");
  EXPECT_FALSE(std::filesystem::exists(dir_.path() / "o"));
}

}  // namespace
}  // namespace paplan
