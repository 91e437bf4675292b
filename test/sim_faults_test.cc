// Tests of tools/sim/faults.cc and of the faults in the closed loop (docs/fault_injection.md):
// the grammar and its errors, the injector's streams, each class doing what it says
// in a short flight with the test planner, and fault-free flights unchanged.
#include "sim/faults.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "sim/closed_loop.h"
#include "sim/records.h"
#include "sim/report.h"
#include "sim/vehicle.h"
#include "sim/worlds.h"
#include "testing/sim_test_planner.h"

namespace paplan::sim {
namespace {

PlanResult TestPlanner(const PlanRequest& req) { return testing::StraightLinePlanner(req); }

FaultSpec Parse(const std::string& spec) {
  Expected<FaultSpec> f = ParseFaults(spec);
  EXPECT_TRUE(f.ok()) << spec << ": " << f.status().message();
  return f.ok() ? f.value() : FaultSpec();
}

SimOptions Short(const World& w, const std::string& faults, double seconds) {
  SimOptions o = DefaultSimOptions(w);
  o.max_duration_s = seconds;
  o.faults = Parse(faults);
  return o;
}

bool Has(const FrameRecord& f, FaultClass c) {
  std::stringstream names(f.injected);
  for (std::string n; std::getline(names, n, '+');)
    if (n == ToString(c)) return true;
  return false;
}

// Bit for bit (NaN pos_std included), but for the fault columns.
void ExpectSameFrames(const RunResult& a, const RunResult& b) {
  ASSERT_EQ(a.frames.size(), b.frames.size());
  for (std::size_t k = 0; k < a.frames.size(); ++k) {
    const FrameRecord &x = a.frames[k], &y = b.frames[k];
    EXPECT_EQ(x.p_true, y.p_true) << k;
    EXPECT_EQ(x.p_est, y.p_est) << k;
    EXPECT_EQ(x.R_true, y.R_true) << k;
    EXPECT_EQ(x.R_est, y.R_est) << k;
    EXPECT_EQ(x.omega, y.omega) << k;
    EXPECT_EQ(x.features_in_fov, y.features_in_fov) << k;
    EXPECT_EQ(x.tracked, y.tracked) << k;
    EXPECT_EQ(x.map_size, y.map_size) << k;
    EXPECT_EQ(x.has_pos_std, y.has_pos_std) << k;
    if (x.has_pos_std) { EXPECT_EQ(x.pos_std_m, y.pos_std_m) << k; }
    EXPECT_EQ(x.path_length_m, y.path_length_m) << k;
    EXPECT_EQ(x.plan_status, y.plan_status) << k;
    EXPECT_EQ(x.vio, y.vio) << k;
  }
  EXPECT_EQ(a.metrics.final_pos_error_m, b.metrics.final_pos_error_m);
  EXPECT_EQ(a.metrics.rms_pos_error_m, b.metrics.rms_pos_error_m);
  EXPECT_EQ(a.metrics.mean_speed_m_s, b.metrics.mean_speed_m_s);
  EXPECT_EQ(a.metrics.min_clearance_m, b.metrics.min_clearance_m);
}

// --- the grammar ------------------------------------------------------------------------------

TEST(SimFaults, GoodSpecsParseToTheirParameters) {
  EXPECT_FALSE(Parse("").any());
  EXPECT_FALSE(Parse("  none ").any());
  const FaultSpec f = Parse("depth_drop:p=0.05,burst=3;vio_jump:rate=0.1,m=0.3,deg=5;gust:rate=0.05,mps=2");
  EXPECT_TRUE(f.depth_drop.on && f.vio_jump.on && f.gust.on);
  EXPECT_FALSE(f.depth_blind.on || f.latency.on || f.vio_reset.on || f.starve.on || f.wind.on);
  EXPECT_EQ(f.depth_drop.p, 0.05);
  EXPECT_EQ(f.depth_drop.burst, 3);
  EXPECT_EQ(f.vio_jump.m, 0.3);
  EXPECT_EQ(f.vio_jump.deg, 5.0);
  EXPECT_EQ(f.gust.mps, 2.0);

  const FaultSpec g = Parse(" latency : ms = 100 ; depth_blind:fraction=0.5 ; starve:keep=4,s=0.5 ; wind:dir=90,mps=3");
  EXPECT_EQ(g.latency.ms, 100.0);
  EXPECT_EQ(g.latency.p, 0.05) << "a default";
  EXPECT_EQ(g.depth_blind.fraction, 0.5);
  EXPECT_EQ(g.depth_blind.burst, 5);
  EXPECT_EQ(g.starve.keep, 4);
  EXPECT_EQ(g.starve.s, 0.5);
  EXPECT_EQ(g.starve.rate, 0.05);
  EXPECT_TRUE(std::isnan(g.starve.from));
  EXPECT_EQ(g.wind.dir, 90.0);
  EXPECT_EQ(g.wind.mps, 3.0);

  // A window alone: no random onsets; with a rate: both.
  EXPECT_EQ(Parse("starve:from=1,to=2").starve.rate, 0.0);
  EXPECT_EQ(Parse("starve:from=1,to=2,rate=0.3").starve.rate, 0.3);

  // all: every class at its defaults; a class also named keeps its own parameters.
  const FaultSpec a = Parse("all");
  for (int i = 0; i < kFaultClasses; ++i) EXPECT_TRUE(a.on(static_cast<FaultClass>(i))) << i;
  EXPECT_EQ(ToString(a), ToString(Parse("depth_drop;depth_blind;latency;vio_jump;vio_reset;starve;gust;wind")));
  for (const char* s : {"all;gust:mps=3", "gust:mps=3;all"}) {
    const FaultSpec b = Parse(s);
    EXPECT_EQ(b.gust.mps, 3.0) << s;
    EXPECT_EQ(b.depth_drop.p, FaultSpec().depth_drop.p) << s;
    EXPECT_TRUE(b.wind.on) << s;
  }
}

TEST(SimFaults, TheCanonicalSpecParsesBackToTheSameFaults) {
  EXPECT_EQ(ToString(FaultSpec()), "");
  EXPECT_EQ(ToString(Parse("gust")), "gust:rate=0.05,mps=2");
  for (const char* s : {"all", "starve:from=1.5,to=2.25,keep=3;wind:dir=-45,drag=0.2",
                               "depth_drop:p=0.123456789,burst=7;latency:ms=33.3"}) {
    const std::string canonical = ToString(Parse(s));
    EXPECT_EQ(ToString(Parse(canonical)), canonical) << s;
  }
  EXPECT_EQ(ToString(Parse("starve:from=1,to=2")), "starve:rate=0,s=0.2,keep=0,from=1,to=2");
}

TEST(SimFaults, EachBadSpecNamesItsField) {
  for (const auto& [spec, message] : std::vector<std::pair<std::string, std::string>>{
           {"vio_jump:m=-1", "vio_jump.m: must be >= 0, got -1"},
           {"depth_drop:p=2", "depth_drop.p: must be in [0, 1], got 2"},
           {"depth_drop:burst=2.5", "depth_drop.burst: must be an integer in [1, 100000], got 2.5"},
           {"depth_drop:burst=0", "depth_drop.burst: must be an integer in [1, 100000], got 0"},
           {"depth_blind:fraction=0", "depth_blind.fraction: must be in (0, 1], got 0"},
           {"latency:ms=0", "latency.ms: must be in (0, 10000], got 0"},
           {"latency:p=-0.1", "latency.p: must be in [0, 1], got -0.1"},
           {"vio_jump:deg=200", "vio_jump.deg: must be in [0, 180], got 200"},
           {"vio_reset:s=-1", "vio_reset.s: must be in (0, 3600], got -1"},
           {"vio_reset:rate=-1", "vio_reset.rate: must be >= 0, got -1"},
           {"starve:keep=-1", "starve.keep: must be an integer in [0, 100000], got -1"},
           {"starve:from=2,to=1", "starve.to: must be > starve.from (2), got 1"},
           {"starve:from=2", "starve.to: needed with starve.from"},
           {"gust:mps=-2", "gust.mps: must be in [0, 50], got -2"},
           {"wind:dir=400", "wind.dir: must be in [-360, 360], got 400"},
           {"wind:drag=-1", "wind.drag: must be in [0, 100], got -1"},
           {"vio_jump:x=1", "vio_jump.x: unknown parameter (vio_jump has rate, m, deg)"},
           {"vio_jump:m=abc", "vio_jump.m: expected a finite number, got \"abc\""},
           {"vio_jump:m=", "vio_jump.m: expected a finite number, got \"\""},
           {"vio_jump:m=inf", "vio_jump.m: expected a finite number, got \"inf\""},
           {"vio_jump:m=nan", "vio_jump.m: expected a finite number, got \"nan\""},
           {"vio_jump:m=1x", "vio_jump.m: expected a finite number, got \"1x\""},
           {"vio_jump:m", "vio_jump: expected key=value, got \"m\""},
           {"vio_jump:", "vio_jump: expected key=value, got \"\""},
           {"vio_jump:=3", "vio_jump: expected key=value, got \"=3\""},
           {"gust:mps=1,mps=2", "gust.mps: given twice"},
           {"gust;gust", "gust: given twice"},
           {"all;all", "all: given twice"},
           {"all:p=1", "all: takes no parameters"},
           {"gust;;wind", "an empty class (\";\" at an end or twice in a row)"},
           {"gust;", "an empty class (\";\" at an end or twice in a row)"},
           {"bogus", "\"bogus\": unknown fault class (expected depth_drop|depth_blind|latency|vio_jump|vio_reset|"
                     "starve|gust|wind|all)"},
           {":p=1", "a class: unknown fault class"},
       }) {
    Expected<FaultSpec> f = ParseFaults(spec);
    ASSERT_FALSE(f.ok()) << spec;
    EXPECT_EQ(f.status().code(), core::StatusCode::kInvalidArgument) << spec;
    EXPECT_EQ(f.status().message().substr(0, message.size()), message) << spec;
  }
}

TEST(SimFaults, ASpecBuiltInCodeIsValidatedWithTheSimOptions) {
  const World w = MakeWorld("plane").value();
  SimOptions o = DefaultSimOptions(w);
  o.faults.gust.on = true;
  o.faults.gust.mps = -1.0;
  EXPECT_EQ(o.Validate().message(), "faults: gust.mps: must be in [0, 50], got -1");
  o.faults.gust.on = false;  // the parameters of a class that is off are not looked at
  EXPECT_TRUE(o.Validate().ok());
  o.faults.depth_drop.on = true;
  o.faults.depth_drop.burst = 0;
  EXPECT_FALSE(RunSimulation(w, o, TestPlanner).ok());
}

// --- the injector -----------------------------------------------------------------------------

TEST(SimFaults, TheInjectorIsSeededAndEachClassHasItsOwnStream) {
  const FaultSpec all = Parse("all");
  auto draws = [](const FaultSpec& f, std::uint64_t seed, FaultClass c) {
    FaultInjector in(f, seed, 15.0);
    std::vector<int> frames;
    for (int k = 0; k < 3000; ++k) {
      const FrameInjection j = in.Next(k, k / 15.0);
      const bool on = c == FaultClass::kDepthDrop ? j.depth_drop : c == FaultClass::kGust ? j.gust : j.vio_jump;
      if (on) frames.push_back(k);
    }
    return frames;
  };
  for (FaultClass c : {FaultClass::kDepthDrop, FaultClass::kGust, FaultClass::kVioJump}) {
    const std::vector<int> a = draws(all, 7, c);
    EXPECT_FALSE(a.empty()) << ToString(c);
    EXPECT_EQ(a, draws(all, 7, c)) << ToString(c);
    EXPECT_NE(a, draws(all, 8, c)) << ToString(c);
    // The same events whatever the other classes are.
    FaultSpec alone;
    if (c == FaultClass::kDepthDrop) alone.depth_drop = all.depth_drop;
    if (c == FaultClass::kGust) alone.gust = all.gust;
    if (c == FaultClass::kVioJump) alone.vio_jump = all.vio_jump;
    EXPECT_EQ(a, draws(alone, 7, c)) << ToString(c);
  }
  // The rates: 3000 frames = 200 s; gust 0.05/s → about 10, depth_drop 5 % of frames → about
  // 150 onsets of 3 frames (~13 % of the frames, with the bursts).
  const int gusts = static_cast<int>(draws(all, 7, FaultClass::kGust).size());
  EXPECT_GE(gusts, 2);
  EXPECT_LE(gusts, 25);
  const int dropped = static_cast<int>(draws(all, 7, FaultClass::kDepthDrop).size());
  EXPECT_GT(dropped, 250);
  EXPECT_LT(dropped, 600);
}

TEST(SimFaults, BurstsAndResetsLastTheirFrames) {
  FaultInjector in(Parse("depth_drop:p=1,burst=4;vio_reset:rate=1000,s=0.2;starve:from=1,to=1.2"), 1, 15.0);
  std::vector<FrameInjection> j;
  for (int k = 0; k < 30; ++k) j.push_back(in.Next(k, k / 15.0));
  for (const FrameInjection& f : j) EXPECT_TRUE(f.depth_drop);
  // Lost 3 frames (0.2 s), re-initialised at the fourth, then lost again at once (rate 1000/s).
  for (int k = 0; k < 3; ++k) EXPECT_TRUE(j[k].vio_lost && !j[k].vio_restart) << k;
  EXPECT_TRUE(!j[3].vio_lost && j[3].vio_restart);
  EXPECT_TRUE(j[4].vio_lost);
  for (int k = 0; k < 30; ++k) EXPECT_EQ(j[k].starve, k >= 15 && k < 18) << k;
}

// --- the closed loop ----------------------------------------------------------------------------

// Every class on but none that can act (zero probabilities and rates): the fault streams are
// drawn and nothing else changes, bit for bit.
TEST(SimFaults, FaultsThatNeverActLeaveTheFlightBitIdentical) {
  const World w = MakeWorld("box").value();
  SimOptions plain = DefaultSimOptions(w);
  plain.max_duration_s = 6.0;
  SimOptions idle = plain;
  idle.faults = Parse("depth_drop:p=0;depth_blind:p=0;latency:p=0;vio_jump:rate=0;vio_reset:rate=0;starve:rate=0;"
                      "gust:rate=0");
  const RunResult a = RunOnce(w, plain, TestPlanner, 0).value();
  const RunResult b = RunOnce(w, idle, TestPlanner, 0).value();
  ExpectSameFrames(a, b);
  for (const FrameRecord& f : b.frames) EXPECT_EQ(f.injected, "");
  EXPECT_EQ(b.metrics.unplanned_frames, 0);
  // And the rigid body, whose state a gust would touch.
  plain.vehicle.rigid_body = idle.vehicle.rigid_body = true;
  plain.max_duration_s = idle.max_duration_s = 2.0;
  ExpectSameFrames(RunOnce(w, plain, TestPlanner, 1).value(), RunOnce(w, idle, TestPlanner, 1).value());
}

TEST(SimFaults, TheSameSeedGivesTheSameFaultyFlightAndAnotherSeedOthers) {
  const World w = MakeWorld("plane").value();
  SimOptions o = Short(w, "all;vio_jump:rate=1;gust:rate=1", 5.0);
  const RunResult a = RunOnce(w, o, TestPlanner, 0).value();
  const RunResult b = RunOnce(w, o, TestPlanner, 0).value();
  ExpectSameFrames(a, b);
  std::vector<std::string> ia, ib, ic;
  for (const FrameRecord& f : a.frames) ia.push_back(f.injected);
  for (const FrameRecord& f : b.frames) ib.push_back(f.injected);
  EXPECT_EQ(ia, ib);
  EXPECT_GT(std::count_if(ia.begin(), ia.end(), [](const std::string& s) { return !s.empty(); }), 5);
  o.seed = 2;
  const RunResult c = RunOnce(w, o, TestPlanner, 0).value();
  for (const FrameRecord& f : c.frames) ic.push_back(f.injected);
  EXPECT_NE(ia, ic);
}

TEST(SimFaults, ADroppedDepthFrameIsNotPlannedAndTheVehicleFliesOn) {
  const World w = MakeWorld("plane").value();
  const SimOptions o = Short(w, "depth_drop:p=0.3,burst=3", 6.0);
  std::set<int> planned;
  auto recording = [&](const PlanRequest& req) {
    planned.insert(req.frame);
    return TestPlanner(req);
  };
  const RunResult r = RunOnce(w, o, recording, 0).value();
  const RunMetrics& m = r.metrics;
  int dropped = 0, moving = 0;
  for (std::size_t k = 0; k + 1 < r.frames.size(); ++k) {
    const FrameRecord& f = r.frames[k];
    const bool drop = Has(f, FaultClass::kDepthDrop);
    EXPECT_EQ(planned.count(static_cast<int>(k)) == 0, drop) << k;
    EXPECT_EQ(f.plan_status == "dropped", drop) << k;
    if (!drop) continue;
    ++dropped;
    if (f.speed > 0.1) ++moving;
    // A burst is 3 frames at least: a dropped frame has a dropped neighbour within 2 frames.
    int near = 0;
    for (int d = -2; d <= 2; ++d) {
      const int j = static_cast<int>(k) + d;
      if (d != 0 && j >= 0 && j + 1 < static_cast<int>(r.frames.size()) && Has(r.frames[j], FaultClass::kDepthDrop)) ++near;
    }
    EXPECT_GE(near, 1) << k;
  }
  EXPECT_GE(dropped, 6);
  EXPECT_GT(moving, 0) << "the vehicle keeps flying its trajectory through the dropped frames";
  EXPECT_EQ(m.unplanned_frames, dropped);
  EXPECT_EQ(m.injected[FaultClass::kDepthDrop], dropped);
  EXPECT_EQ(m.plans.total() + m.unplanned_frames, m.frames - 1);

  // p = 1: never planned, the vehicle never leaves the start and stalls.
  const RunResult s = RunOnce(w, Short(w, "depth_drop:p=1,burst=3", 6.0), recording, 1).value();
  EXPECT_EQ(s.metrics.plans.total(), 0);
  EXPECT_EQ(s.metrics.end_reason, EndReason::kStalled);
  EXPECT_EQ(s.metrics.path_length_m, 0.0);
}

TEST(SimFaults, ABlindDepthFrameReachesThePlannerWithItsPixelsInvalid) {
  const World w = MakeWorld("box").value();
  std::map<int, double> valid;  // frame → valid fraction
  auto recording = [&](const PlanRequest& req) {
    valid[req.frame] = req.depth.valid_fraction();
    return TestPlanner(req);
  };
  SimOptions o = Short(w, "depth_blind:p=1,fraction=1", 2.0);
  const RunResult all = RunOnce(w, o, recording, 0).value();
  ASSERT_GT(valid.size(), 10u);
  for (const auto& [k, v] : valid) {
    EXPECT_EQ(v, 0.0) << k;
    EXPECT_TRUE(Has(all.frames[k], FaultClass::kDepthBlind)) << k;
  }
  // Half the pixels, under the policy as usual (here max_range: the invalid pixels are far).
  valid.clear();
  std::vector<core::DepthImage> seen;
  auto keep = [&](const PlanRequest& req) {
    seen.push_back(req.depth);
    return TestPlanner(req);
  };
  o.faults = Parse("depth_blind:p=1,fraction=0.5");
  o.max_duration_s = 0.5;
  RunOnce(w, o, keep, 0).value();
  std::vector<core::DepthImage> clean;
  auto keep_clean = [&](const PlanRequest& req) {
    clean.push_back(req.depth);
    return TestPlanner(req);
  };
  o.faults = FaultSpec();
  RunOnce(w, o, keep_clean, 0).value();
  ASSERT_EQ(seen.size(), clean.size());
  ASSERT_FALSE(seen.empty());
  for (std::size_t k = 0; k < seen.size(); ++k) {
    EXPECT_NEAR(seen[k].valid_fraction(), 0.5 * clean[k].valid_fraction(), 0.03) << k;
    EXPECT_EQ(seen[k].policy().invalid, o.depth_policy.invalid);
    for (int v = 0; v < seen[k].height(); ++v)
      for (int u = 0; u < seen[k].width(); ++u)
        if (seen[k].valid(u, v)) { EXPECT_EQ(seen[k].at(u, v), clean[k].at(u, v)); }
  }
}

TEST(SimFaults, ALatePlanKeepsThePlannerBusyAndArrivesByItsTimeStamp) {
  const World w = MakeWorld("plane").value();
  const SimOptions o = Short(w, "latency:p=1,ms=200", 3.0);  // 3 frame periods
  std::vector<int> planned;
  auto recording = [&](const PlanRequest& req) {
    planned.push_back(req.frame);
    return TestPlanner(req);
  };
  const RunResult r = RunOnce(w, o, recording, 0).value();
  ASSERT_GT(planned.size(), 5u);
  for (std::size_t i = 0; i < planned.size(); ++i) EXPECT_EQ(planned[i], static_cast<int>(3 * i));
  for (std::size_t k = 0; k + 1 < r.frames.size(); ++k) {
    EXPECT_TRUE(Has(r.frames[k], FaultClass::kLatency)) << k;
    EXPECT_EQ(r.frames[k].plan_status == "busy", k % 3 != 0) << k;
  }
  // Frame 0's plan reaches the vehicle at frame 3: until then it holds at the start.
  for (int k = 0; k <= 3; ++k) EXPECT_LT((r.frames[k].p_true - w.start).norm(), 1e-12) << k;
  EXPECT_GT((r.frames[5].p_true - w.start).norm(), 1e-3);
  EXPECT_EQ(r.metrics.plans.total() + r.metrics.unplanned_frames, r.metrics.frames - 1);
}

TEST(SimFaults, AVioJumpMovesTheEstimateButNotTheTruthAndTrackingGoesOn) {
  const World w = MakeWorld("plane").value();
  const SimOptions o = Short(w, "vio_jump:rate=1,m=0.4,deg=8", 6.0);
  const RunResult r = RunOnce(w, o, TestPlanner, 0).value();
  int jumps = 0;
  for (std::size_t k = 1; k + 6 < r.frames.size(); ++k) {
    const FrameRecord &a = r.frames[k - 1], &b = r.frames[k];
    if (!Has(b, FaultClass::kVioJump) || Has(a, FaultClass::kVioJump)) continue;
    ++jumps;
    const Vec3 step_error = (b.p_est - b.p_true) - (a.p_est - a.p_true);
    EXPECT_NEAR(step_error.head<2>().norm(), 0.4, 0.02) << k;
    EXPECT_LT(std::abs(step_error.z()), 0.02) << k;
    const double yaw_error_step = std::remainder((b.yaw_est - b.yaw_true) - (a.yaw_est - a.yaw_true), 2.0 * M_PI);
    EXPECT_NEAR(std::abs(yaw_error_step), 8.0 * M_PI / 180.0, 0.01) << k;
    EXPECT_LT((b.p_true - a.p_true).norm(), 1.6 / 15.0 + 1e-3) << "the truth moves on as it flies";
    // A re-localisation, not a glitch: the VIO tracks on from the jumped pose.
    const FrameRecord& later = r.frames[k + 5];
    if (!Has(later, FaultClass::kVioJump) && !Has(r.frames[k + 1], FaultClass::kVioJump)) {
      EXPECT_EQ(r.frames[k + 1].vio, VioStatus::kTracking) << k;
      EXPECT_GT(r.frames[k + 1].tracked, 10) << k;
    }
  }
  EXPECT_GE(jumps, 1);
  int marked = 0;
  for (const FrameRecord& f : r.frames) marked += Has(f, FaultClass::kVioJump) ? 1 : 0;
  EXPECT_EQ(r.metrics.injected[FaultClass::kVioJump], marked);
  EXPECT_FALSE(r.metrics.vio_failure);
}

TEST(SimFaults, AVioResetIsLostForItsSecondsAndTheRunGoesOn) {
  const World w = MakeWorld("plane").value();
  const SimOptions o = Short(w, "vio_reset:rate=0.5,s=1", 8.0);
  std::map<int, PlanRequest> seen;
  auto recording = [&](const PlanRequest& req) {
    seen[req.frame] = req;
    return TestPlanner(req);
  };
  const RunResult r = RunOnce(w, o, recording, 2).value();
  EXPECT_FALSE(r.metrics.vio_failure);
  int lost = 0, longest = 0, run = 0, restarts = 0;
  for (const FrameRecord& f : r.frames) lost += Has(f, FaultClass::kVioReset) ? 1 : 0;
  for (std::size_t k = 0; k + 1 < r.frames.size(); ++k) {
    const FrameRecord& f = r.frames[k];
    const bool reset = Has(f, FaultClass::kVioReset);
    ASSERT_EQ(seen.count(static_cast<int>(k)), 1u) << k;
    const PlanRequest& q = seen[static_cast<int>(k)];
    EXPECT_EQ(q.vio_lost, f.vio != VioStatus::kTracking) << k;
    EXPECT_EQ(std::isnan(q.position_std_m), !f.has_pos_std) << k;
    if (f.has_pos_std) { EXPECT_EQ(q.position_std_m, f.pos_std_m) << k; }
    if (reset) {
      ++run;
      EXPECT_EQ(f.vio, VioStatus::kLost) << k;
      EXPECT_TRUE(q.vio_lost) << k;
      EXPECT_TRUE(q.vio_landmarks.empty()) << "the map is lost with the VIO";
      EXPECT_EQ(f.tracked, 0) << k;
    } else {
      if (run > 0) {
        ++restarts;
        EXPECT_EQ(f.vio, VioStatus::kTracking) << "re-initialised at frame " << k;
        EXPECT_GT(f.map_size, 0) << k;
      }
      longest = std::max(longest, run);
      run = 0;
    }
  }
  EXPECT_GE(restarts, 1);
  EXPECT_EQ(longest, 15) << "1 s at 15 Hz";
  EXPECT_EQ(lost, r.metrics.injected[FaultClass::kVioReset]);
  EXPECT_GE(r.metrics.lost_frames, lost);
  EXPECT_GT(r.frames.back().t, 3.0) << "the run went on";
}

TEST(SimFaults, StarvationLeavesTheSensorWithoutFeaturesInItsWindow) {
  const World w = MakeWorld("plane").value();
  // 3 frames: the VIO (max_lost_frames 3) is lost and recovers.
  const RunResult r = RunOnce(w, Short(w, "starve:from=1,to=1.2", 3.0), TestPlanner, 0).value();
  ASSERT_GT(r.frames.size(), 30u);
  for (const FrameRecord& f : r.frames) {
    const bool in = f.t >= 1.0 - 1e-9 && f.t < 1.2 - 1e-9;
    EXPECT_EQ(Has(f, FaultClass::kStarve), in) << f.t;
    if (in) {
      EXPECT_EQ(f.features_in_fov, 0) << f.t;
      EXPECT_EQ(f.vio, VioStatus::kLost) << f.t;
    } else {
      EXPECT_GT(f.features_in_fov, 20) << f.t;
    }
  }
  EXPECT_FALSE(r.metrics.vio_failure);
  EXPECT_EQ(r.metrics.injected[FaultClass::kStarve], 3);
  // keep: at most that many; longer than the VIO can dead-reckon, the run ends as a VIO failure.
  const RunResult k = RunOnce(w, Short(w, "starve:from=1,to=3,keep=4", 4.0), TestPlanner, 0).value();
  for (const FrameRecord& f : k.frames)
    if (Has(f, FaultClass::kStarve)) { EXPECT_LE(f.features_in_fov, 4); }
  EXPECT_TRUE(k.metrics.vio_failure);
  EXPECT_LT(k.frames.back().t, 1.5);
}

// A gust after frame k's plan: the flight is the fault-free one up to frame k, and the rigid
// body's velocity at frame k + 1 differs by the impulse less what the controller took off in
// one frame period.
TEST(SimFaults, AGustPushesTheRigidBody) {
  const World w = MakeWorld("plane").value();
  SimOptions o = Short(w, "gust:rate=2,mps=1.5", 2.5);
  o.vehicle.rigid_body = true;
  SimOptions plain = o;
  plain.faults = FaultSpec();
  const RunResult g = RunOnce(w, o, TestPlanner, 0).value();
  const RunResult p = RunOnce(w, plain, TestPlanner, 0).value();
  std::size_t first = 0;
  while (first < g.frames.size() && !Has(g.frames[first], FaultClass::kGust)) ++first;
  ASSERT_LT(first + 1, std::min(g.frames.size(), p.frames.size())) << "no gust";
  for (std::size_t k = 0; k <= first; ++k) EXPECT_EQ(g.frames[k].p_true, p.frames[k].p_true) << k;
  // The velocity from the positions' finite differences is too coarse; the state's own speed
  // and the position offset tell the push.
  const double dv = std::abs(g.frames[first + 1].speed - p.frames[first + 1].speed);
  const Vec3 dp = g.frames[first + 1].p_true - p.frames[first + 1].p_true;
  EXPECT_GT(dp.head<2>().norm(), 0.5 * 1.5 / 15.0) << "displaced by about mps · dt";
  EXPECT_LT(dp.head<2>().norm(), 1.5 / 15.0 + 1e-3);
  EXPECT_LT(std::abs(dp.z()), 0.2 * dp.head<2>().norm());
  EXPECT_LT(dv, 1.5 + 1e-6);
  EXPECT_GT(g.metrics.injected[FaultClass::kGust], 0);
}

TEST(SimFaults, AGustDisplacesThePerfectVehicleUntilTheTrackingRemovesIt) {
  const VehicleOptions perfect;
  Vehicle v(perfect, Vec3(0, 0, 1), 0.0);
  v.Push(Vec3(2.0, 0.0, 0.0));
  EXPECT_NEAR(v.state().velocity.x(), 2.0, 1e-12) << "the impulse, at once";
  EXPECT_EQ(v.state().position, Vec3(0, 0, 1));
  double peak = 0.0;
  for (int i = 1; i <= 300; ++i) {
    v.AdvanceTo(i * 0.01);
    peak = std::max(peak, v.state().position.x());
  }
  // e'' = −16 e − 5.6 e' from e' = 2: a peak of (2/ω_d) e^{−ζω_n t*} sin(ω_d t*) = 0.229 m.
  EXPECT_NEAR(peak, 0.229, 0.005);
  EXPECT_LT(v.disturbance().norm(), 2e-3) << "removed after 3 s";
  EXPECT_LT(v.state().velocity.norm(), 1e-2);

  VehicleOptions rigid;
  rigid.rigid_body = true;
  Vehicle b(rigid, Vec3(0, 0, 1), 0.0);
  b.AdvanceTo(0.5);
  const Vec3 before = b.state().velocity;
  b.Push(Vec3(0.0, -1.0, 0.0));
  EXPECT_NEAR((b.state().velocity - before - Vec3(0.0, -1.0, 0.0)).norm(), 0.0, 1e-12);
  for (int i = 1; i <= 400; ++i) b.AdvanceTo(0.5 + i * 0.01);
  EXPECT_LT((b.state().position - Vec3(0, 0, 1)).norm(), 0.01) << "the controller brings it back";
}

// A steady wind: the controller (no integral term) holds the vehicle off by drag·w/k_x.
TEST(SimFaults, ASteadyWindHoldsTheVehicleOffItsReference) {
  for (bool rigid_body : {false, true}) {
    VehicleOptions o;
    o.rigid_body = rigid_body;
    Vehicle v(o, Vec3(0, 0, 1), 0.0);
    v.SetWind(Vec3(0.0, 3.0, 0.0), 0.4);
    for (int i = 1; i <= 800; ++i) v.AdvanceTo(i * 0.01);
    const Vec3 off = v.state().position - Vec3(0, 0, 1);
    EXPECT_NEAR(off.y(), 0.4 * 3.0 / 16.0, 0.01) << rigid_body;
    EXPECT_LT(std::abs(off.x()), 1e-3) << rigid_body;
    EXPECT_LT(v.state().velocity.norm(), 1e-3) << rigid_body;
  }
}

// Every class in one flight: the records name what acted, and the counts in the metrics, the
// summary and frames.csv agree; the response of the planner is recorded.
TEST(SimFaults, TheRecordsAndTheMetricsCountTheInjectedFaults) {
  const World w = MakeWorld("plane").value();
  SimOptions o = Short(w, "all;vio_jump:rate=1;gust:rate=1;depth_blind:p=0.2", 5.0);
  o.runs = 2;
  auto responding = [](const PlanRequest& req) {
    PlanResult r = TestPlanner(req);
    r.response = req.vio_lost ? "vio_lost" : "";
    return r;
  };
  const SimResult s = RunSimulation(w, o, responding).value();
  FaultCounts total;
  for (const RunResult& run : s.runs) {
    FaultCounts counted;
    for (const FrameRecord& f : run.frames) {
      FaultMarks marks{};
      for (int i = 0; i < kFaultClasses; ++i) marks[i] = Has(f, static_cast<FaultClass>(i));
      EXPECT_EQ(FaultNames(marks), f.injected);
      EXPECT_FALSE(marks[static_cast<int>(FaultClass::kWind)]) << "wind blows all the time, unmarked";
      counted.Add(marks);
      if (f.plan_status != "" && f.plan_status != "dropped" && f.plan_status != "busy") {
        EXPECT_EQ(f.response, f.vio == VioStatus::kTracking ? "" : "vio_lost");
      }
    }
    EXPECT_EQ(counted.frames, run.metrics.injected.frames);
    total += counted;
  }
  EXPECT_EQ(total.frames, s.summary.injected.frames);
  int kinds = 0;
  for (int i = 0; i < kFaultClasses; ++i) kinds += total.frames[i] > 0 ? 1 : 0;
  EXPECT_GE(kinds, 4);

  // frames.csv: the two columns, last.
  const std::string csv = FramesCsv({s});
  const std::string header = csv.substr(0, csv.find('\n'));
  EXPECT_EQ(header.substr(header.size() - std::string(",plan_status,injected,response").size()),
            ",plan_status,injected,response");
  const std::vector<std::string>& cols = FramesCsvColumns();
  EXPECT_EQ(cols[cols.size() - 2], "injected");
  // metrics.json: the spec and the counts.
  const nlohmann::json j = MetricsDocument({s});
  EXPECT_EQ(j["faults"], ToString(o.faults));
  EXPECT_EQ(j["summary"]["injected"]["gust"], s.summary.injected[FaultClass::kGust]);
  EXPECT_EQ(j["runs"][1]["injected"]["depth_drop"], s.runs[1].metrics.injected[FaultClass::kDepthDrop]);
  EXPECT_EQ(j["runs"][0]["unplanned_frames"], s.runs[0].metrics.unplanned_frames);
  EXPECT_FALSE(j["summary"]["injected"].contains("wind"));
  const std::string md = ReportMarkdown({s}, {});
  EXPECT_NE(md.find("injected faults `" + ToString(o.faults) + "`"), std::string::npos);
  EXPECT_NE(md.find("## Injected faults"), std::string::npos);

  // Without faults: empty columns, an empty spec, zero counts.
  SimOptions plain = Short(w, "", 1.0);
  const SimResult q = RunSimulation(w, plain, TestPlanner).value();
  for (const FrameRecord& f : q.runs[0].frames) EXPECT_TRUE(f.injected.empty() && f.response.empty());
  const nlohmann::json jq = MetricsDocument({q});
  EXPECT_EQ(jq["faults"], "");
  EXPECT_EQ(jq["summary"]["injected"]["depth_drop"], 0);
  EXPECT_NE(ReportMarkdown({q}, {}).find("; no injected faults"), std::string::npos);
}

}  // namespace
}  // namespace paplan::sim
