// Tests of tools/sim/closed_loop.cc: short deterministic closed-loop flights with the test
// planner of test/testing/sim_test_planner.h and with scripted planners.
#include "sim/closed_loop.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "sim/worlds.h"
#include "testing/sim_test_planner.h"

namespace paplan::sim {
namespace {

PlanResult TestPlanner(const PlanRequest& req) { return testing::StraightLinePlanner(req); }

// A planner that ignores obstacles: straight to the goal at about 1 m/s.
PlanResult Blind(const PlanRequest& req) {
  PlanResult r;
  r.ok = true;
  const double T = std::max(1.0, 1.875 * (req.goal - req.estimated_state.p).norm() / 1.0);
  r.trajectory = core::Trajectory::MinJerk(req.estimated_state.p, req.estimated_state.v, req.estimated_state.a,
                                           req.goal, T);
  return r;
}

SimOptions ShortOptions(const World& w) {
  SimOptions o = DefaultSimOptions(w);
  o.max_duration_s = 15.0;
  return o;
}

// The test planner is myopic: now and then it stops 1 m in front of the box, which it cannot see
// round. Of runs 0–11, 3 stall on x86-64 and 6 under arm64 emulation: a closed loop amplifies
// last-bit differences, so which runs stall is fixed on one machine but not across
// architectures (docs/arm64.md). 5 of these 8 runs must arrive (6 and 5 do), and none may collide.
TEST(SimClosedLoop, ShortRunsWithTheTestPlannerReachTheGoalWithoutCollision) {
  const World w = MakeWorld("box").value();
  const SimOptions o = ShortOptions(w);
  int arrived = 0;
  std::string outcomes;  // per run, for the failure message
  for (int run = 0; run < 8; ++run) {
    Expected<RunResult> r = RunOnce(w, o, TestPlanner, run);
    ASSERT_TRUE(r.ok()) << r.status().message();
    const RunMetrics& m = r->metrics;
    EXPECT_FALSE(m.collision) << run;
    EXPECT_FALSE(m.vio_failure) << run;
    EXPECT_GT(m.min_clearance_m, o.radius_true_m) << run;
    EXPECT_EQ(m.frames, static_cast<int>(r->frames.size()));
    EXPECT_GT(m.plans.new_plan, 0);
    EXPECT_EQ(m.plans.total(), m.frames - 1) << "every frame but the last is planned";
    EXPECT_NEAR(m.mean_speed_m_s, m.path_length_m / m.flight_time_s, 1e-12);
    outcomes += " " + std::to_string(run) + (m.goal_reached ? ":goal" : ":stalled");
    if (!m.goal_reached) {
      EXPECT_EQ(m.end_reason, EndReason::kStalled) << run;
      continue;
    }
    ++arrived;
    ASSERT_TRUE(std::isfinite(m.final_pos_error_m));
    EXPECT_LT(m.final_pos_error_m, 0.2);
    EXPECT_GT(m.final_pos_error_m, 0.0);
    EXPECT_LE((r->frames.back().p_est - w.goal).norm(), o.goal_tolerance_m);
    // The straight line to the goal's tolerance circle is the shortest flight; round the box is longer.
    EXPECT_GT(m.path_length_m, (w.goal - w.start).norm() - o.goal_tolerance_m + 0.2) << "it went round the box";
    EXPECT_GT(m.mean_features_in_fov, 20.0);
    EXPECT_TRUE(std::isfinite(m.mean_pos_std_m));
    EXPECT_GT(m.mean_angular_velocity_rad_s, 0.0);
  }
  EXPECT_GE(arrived, 5) << outcomes;
  std::printf("[ runs ]%s\n", outcomes.c_str());
}

TEST(SimClosedLoop, TheSameSeedGivesTheSameMetricsAndAnotherSeedOthers) {
  const World w = MakeWorld("box").value();
  SimOptions o = ShortOptions(w);
  o.runs = 1;
  const SimResult a = RunSimulation(w, o, TestPlanner).value();
  const SimResult b = RunSimulation(w, o, TestPlanner).value();
  o.seed = 2;
  const SimResult c = RunSimulation(w, o, TestPlanner).value();
  const RunMetrics &ma = a.runs[0].metrics, &mb = b.runs[0].metrics, &mc = c.runs[0].metrics;
  EXPECT_EQ(ma.final_pos_error_m, mb.final_pos_error_m);
  EXPECT_EQ(ma.mean_pos_std_m, mb.mean_pos_std_m);
  EXPECT_EQ(ma.mean_angular_velocity_rad_s, mb.mean_angular_velocity_rad_s);
  EXPECT_EQ(ma.mean_features_in_fov, mb.mean_features_in_fov);
  EXPECT_EQ(ma.mean_speed_m_s, mb.mean_speed_m_s);
  EXPECT_EQ(ma.frames, mb.frames);
  ASSERT_EQ(a.runs[0].frames.size(), b.runs[0].frames.size());
  for (std::size_t k = 0; k < a.runs[0].frames.size(); ++k) {
    EXPECT_EQ(a.runs[0].frames[k].p_true, b.runs[0].frames[k].p_true) << k;
    EXPECT_EQ(a.runs[0].frames[k].p_est, b.runs[0].frames[k].p_est) << k;
  }
  EXPECT_NE(ma.final_pos_error_m, mc.final_pos_error_m);
  EXPECT_EQ(a.summary.mean_final_pos_error_m, b.summary.mean_final_pos_error_m);
}

TEST(SimClosedLoop, ACollisionIsCheckedAgainstTheTrueGeometryAndEndsTheRun) {
  const World w = MakeWorld("box").value();
  SimOptions o = ShortOptions(w);
  o.vio.max_lost_frames = 1000;  // the box fills the view before the crash: keep the VIO going
  const RunResult r = RunOnce(w, o, Blind, 0).value();
  EXPECT_TRUE(r.metrics.collision);
  EXPECT_EQ(r.metrics.end_reason, EndReason::kCollision);
  EXPECT_FALSE(r.metrics.goal_reached);
  EXPECT_LE(r.metrics.min_clearance_m, o.radius_true_m);
  // The box's front face is at x = 2.6: the collision happens a radius before it.
  EXPECT_NEAR(r.frames.back().p_true.x(), 2.6 - o.radius_true_m, 0.15);
}

TEST(SimClosedLoop, TheVioFailsWhenItTurnsToABlankWall) {
  const World w = MakeWorld("blank_wall").value();
  const SimOptions o = ShortOptions(w);
  const RunResult r = RunOnce(w, o, Blind, 0).value();  // turns to face the goal at once
  EXPECT_TRUE(r.metrics.vio_failure);
  EXPECT_EQ(r.metrics.end_reason, EndReason::kVioFailure);
  EXPECT_FALSE(r.metrics.goal_reached);
  EXPECT_LE(r.metrics.frames, o.vio.max_lost_frames + 3);
  EXPECT_EQ(r.frames.back().vio, VioStatus::kFailed);
}

TEST(SimClosedLoop, ThePlannerSeesTheEstimateAndTheVioMapButNotTheTruth) {
  const World w = MakeWorld("plane").value();
  SimOptions o = ShortOptions(w);
  std::vector<PlanRequest> seen;
  auto recording = [&](const PlanRequest& req) {
    seen.push_back(req);
    return TestPlanner(req);
  };
  const RunResult r = RunOnce(w, o, recording, 0).value();
  ASSERT_TRUE(r.metrics.goal_reached);
  ASSERT_EQ(seen.size() + 1, r.frames.size()) << "one request per frame but the last";
  double largest_offset = 0.0;
  for (std::size_t k = 0; k < seen.size(); ++k) {
    const PlanRequest& q = seen[k];
    EXPECT_EQ(q.frame, static_cast<int>(k));
    EXPECT_EQ(q.estimated_state.p, r.frames[k].p_est);
    largest_offset = std::max(largest_offset, (q.estimated_state.p - r.frames[k].p_true).norm());
    EXPECT_EQ(q.depth.width(), o.depth.camera.width);
    EXPECT_EQ(q.depth.policy().invalid, core::InvalidDepthPolicy::kMaxRange) << "sky is far, not a wall at 0.5 m";
    EXPECT_EQ(q.k_perc, o.k_perc);
    EXPECT_EQ(q.vio_camera.exposure_s, o.features.camera.exposure_s);
  }
  EXPECT_GT(largest_offset, 0.0) << "the estimate differs from the truth";
  // The landmarks are the VIO's triangulations, never the world's points.
  ASSERT_FALSE(seen.back().vio_landmarks.empty());
  const std::vector<Vec3> truth = w.LandmarkPositions();
  for (const Vec3& l : seen.back().vio_landmarks)
    for (const Vec3& t : truth) ASSERT_NE(l, t);
}

TEST(SimClosedLoop, WithoutAPlanTheVehicleHoversUntilTheTimeout) {
  const World w = MakeWorld("plane").value();
  SimOptions o = ShortOptions(w);
  o.max_duration_s = 1.0;
  const RunResult r = RunOnce(w, o, [](const PlanRequest&) { return PlanResult(); }, 0).value();
  EXPECT_EQ(r.metrics.end_reason, EndReason::kTimeout);
  EXPECT_EQ(r.metrics.plans.no_solution, r.metrics.frames - 1);
  EXPECT_EQ(r.metrics.plans.total(), r.metrics.frames - 1);
  EXPECT_EQ(r.metrics.path_length_m, 0.0);
  EXPECT_EQ(r.frames.back().plan_status, "");
  EXPECT_EQ(r.frames.front().plan_status, "no_solution");
}

TEST(SimClosedLoop, AVehicleThatComesToRestAndStaysEndsStalledWithTheRestLeftOut) {
  const World w = MakeWorld("plane").value();
  SimOptions o = ShortOptions(w);
  o.stall_s = 1.0;
  // One 1 m trajectory in 2 s, then nothing: the vehicle stops 5 m short of the goal.
  const PlannerFn one_metre = [](const PlanRequest& q) {
    PlanResult p;
    if (q.frame != 0) return p;
    p.ok = true;
    p.trajectory = core::Trajectory::MinJerk(q.estimated_state.p, Vec3::Zero(), Vec3::Zero(),
                                             q.estimated_state.p + Vec3(1.0, 0.0, 0.0), 2.0);
    return p;
  };
  const RunResult r = RunOnce(w, o, one_metre, 0).value();
  const RunMetrics& m = r.metrics;
  EXPECT_EQ(m.end_reason, EndReason::kStalled);
  EXPECT_FALSE(m.goal_reached);
  EXPECT_NEAR(m.path_length_m, 1.0, 0.01);
  EXPECT_NEAR(m.final_goal_distance_m, 5.0, 0.01);
  // The flight ends where the speed fell under stall_speed_m_s, just before 2 s, not 1 s later.
  EXPECT_GT(m.flight_time_s, 1.7);
  EXPECT_LE(m.flight_time_s, 2.0 + 1e-9);
  EXPECT_NEAR(r.frames.back().t, m.flight_time_s + o.stall_s, 1.0 / 15 + 1e-9);
  EXPECT_NEAR(m.mean_speed_m_s, m.path_length_m / m.flight_time_s, 1e-12);
  // stall_s = 0 turns the rule off: the same flight hovers to the timeout.
  o.stall_s = 0.0;
  o.max_duration_s = 4.0;
  const RunResult hover = RunOnce(w, o, one_metre, 0).value();
  EXPECT_EQ(hover.metrics.end_reason, EndReason::kTimeout);
  EXPECT_GT(hover.metrics.flight_time_s, 3.9);
}

TEST(SimClosedLoop, PlannerErrorsAndBadOptionsAreReportedNotThrown) {
  const World w = MakeWorld("plane").value();
  const SimOptions o = ShortOptions(w);
  Expected<RunResult> thrown = RunOnce(w, o, [](const PlanRequest&) -> PlanResult { throw std::runtime_error("boom"); }, 0);
  ASSERT_FALSE(thrown.ok());
  EXPECT_EQ(thrown.status().code(), core::StatusCode::kInternal);
  EXPECT_NE(thrown.status().message().find("boom"), std::string::npos);
  Expected<RunResult> elsewhere = RunOnce(w, o, [](const PlanRequest& q) {
    PlanResult r;
    r.ok = true;
    r.trajectory = core::Trajectory::MinJerk(q.estimated_state.p + Vec3(1.0, 0.0, 0.0), Vec3::Zero(), Vec3::Zero(), q.goal, 2.0);
    return r;
  }, 0);
  ASSERT_FALSE(elsewhere.ok());
  EXPECT_NE(elsewhere.status().message().find("estimated_state"), std::string::npos);
  SimOptions bad = o;
  bad.runs = 0;
  Expected<SimResult> none = RunSimulation(w, bad, TestPlanner);
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.status().code(), core::StatusCode::kInvalidArgument);
  EXPECT_NE(none.status().message().find("runs"), std::string::npos);
  bad = o;
  bad.stall_s = -1.0;
  Expected<SimResult> negative = RunSimulation(w, bad, TestPlanner);
  ASSERT_FALSE(negative.ok());
  EXPECT_NE(negative.status().message().find("stall_s"), std::string::npos);
  bad = o;
  bad.world = "moon";
  EXPECT_FALSE(RunSimulation(bad, TestPlanner).ok());
}

TEST(SimClosedLoop, TheSummaryAveragesOnlyTheRunsWhoseVioDidNotFail) {
  std::vector<RunResult> runs(3);
  const double err[3] = {0.1, 0.3, 5.0}, speed[3] = {1.0, 2.0, 9.0};
  for (int i = 0; i < 3; ++i) {
    RunMetrics& m = runs[static_cast<std::size_t>(i)].metrics;
    m.final_pos_error_m = err[i];
    m.rms_pos_error_m = 0.5 * err[i];
    m.mean_speed_m_s = speed[i];
    m.mean_pos_std_m = 0.01 * (i + 1);
    m.mean_angular_velocity_rad_s = 1.0;
    m.mean_features_in_fov = 50.0;
    m.goal_reached = i == 0;
    m.collision = i == 1;
    m.vio_failure = i == 2;
  }
  const SimSummary s = Summarize(runs);
  EXPECT_EQ(s.runs, 3);
  EXPECT_EQ(s.runs_in_means, 2);
  EXPECT_DOUBLE_EQ(s.mean_final_pos_error_m, 0.2);
  EXPECT_DOUBLE_EQ(s.mean_rms_pos_error_m, 0.1);
  EXPECT_DOUBLE_EQ(s.mean_speed_m_s, 1.5);
  EXPECT_DOUBLE_EQ(s.mean_pos_std_m, 0.015);
  EXPECT_EQ(s.vio_failures, 1);
  EXPECT_EQ(s.collisions, 1);
  EXPECT_EQ(s.goal_reached, 1);
  runs.resize(1);
  runs[0].metrics.vio_failure = true;
  EXPECT_TRUE(std::isnan(Summarize(runs).mean_final_pos_error_m));
}

TEST(SimClosedLoop, RunSimulationReportsEachRunAsItFinishes) {
  const World w = MakeWorld("plane").value();
  SimOptions o = ShortOptions(w);
  o.runs = 2;
  std::vector<std::string> lines;
  const SimResult r = RunSimulation(w, o, TestPlanner, [&](const std::string& l) { lines.push_back(l); }).value();
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_NE(lines[1].find("run 2/2"), std::string::npos) << lines[1];
  EXPECT_NE(r.runs[0].metrics.seed, r.runs[1].metrics.seed);
  EXPECT_EQ(r.summary.runs, 2);
}

// The yaw convention end to end (SPEC §3, core::YawOfAttitude): a plan made from the VIO's
// estimate while the vehicle is tilted 38° diagonally to its heading is flown as planned, up to
// the VIO's own small error. When the VIO reported the heading of x_B and the vehicle the
// flatness yaw ψ, the two differed by up to 0.22 rad here and the vehicle flew the plan rotated
// by that (0.50 m off the plan within its 2.5 s; now 2 mm).
TEST(SimClosedLoop, APlanMadeWhileTiltedIsFlownAsPlannedNotRotated) {
  const World w = MakeWorld("plane").value();
  SimOptions o = ShortOptions(w);
  o.features.camera.exposure_s = 0.5e-3;  // little blur at 3.5 m/s
  o.max_duration_s = 6.0;
  constexpr int kReplanFrame = 5;            // t = 0.33 s, near the first plan's largest tilt
  PlanRequest replan_request;
  core::Trajectory replan;
  const PlannerFn scripted = [&](const PlanRequest& q) {
    PlanResult p;
    const core::VehicleState& e = q.estimated_state;
    if (q.frame == 0) {  // 3 m diagonal to the heading (+x) in 1.5 s: up to 38° of tilt
      p.ok = true;
      p.trajectory = core::Trajectory::MinJerk(e.p, e.v, e.a, e.p + Vec3(2.1, 2.1, 0.0), 1.5);
    } else if (q.frame == kReplanFrame) {
      p.ok = true;
      p.trajectory = core::Trajectory::MinJerk(e.p, e.v, e.a, e.p + Vec3(2.0, -1.0, 0.0), 2.5);
      replan_request = q;
      replan = p.trajectory;
    } else {
      p.status = "kept";
    }
    return p;
  };
  const RunResult r = RunOnce(w, o, scripted, 0).value();
  ASSERT_GT(r.frames.size(), static_cast<std::size_t>(kReplanFrame + 30)) << ToString(r.metrics.end_reason);
  ASSERT_EQ(replan_request.frame, kReplanFrame);
  const Mat3& R_est = replan_request.estimated_state.R_WB;
  const double tilt = std::acos(R_est(2, 2)) * 180.0 / M_PI;
  const double heading = std::atan2(R_est(1, 0), R_est(0, 0));
  EXPECT_GT(tilt, 30.0);
  // ψ from y_B (SPEC §3: x_C is horizontal and ⟂ y_B), written out so that this test also runs
  // on code without core::YawOfAttitude.
  const double psi = std::atan2(-R_est(0, 1), R_est(1, 1));
  EXPECT_GT(std::abs(std::remainder(heading - psi, 2 * M_PI)), 0.1) << "a tilt at which the heading of x_B is not ψ";
  EXPECT_NEAR(replan_request.estimated_yaw, psi, 1e-12);
  // The flown displacement against the planned one, over the plan.
  const FrameRecord& at = r.frames[kReplanFrame];
  double largest_yaw_error = 0.0, largest_offset = 0.0;
  for (std::size_t k = kReplanFrame + 1; k < r.frames.size() && r.frames[k].t - at.t <= replan.duration(); ++k) {
    const FrameRecord& f = r.frames[k];
    const Vec3 planned = replan.Position(f.t - at.t) - replan.Position(0.0);
    largest_offset = std::max(largest_offset, (f.p_true - at.p_true - planned).norm());
  }
  for (const FrameRecord& f : r.frames)
    largest_yaw_error = std::max(largest_yaw_error, std::abs(std::remainder(f.yaw_est - f.yaw_true, 2 * M_PI)));
  EXPECT_LT(largest_offset, 0.02) << "the plan was flown rotated";
  EXPECT_LT(largest_yaw_error, 0.01) << "the VIO's yaw is the vehicle's ψ, up to its own error";
}

// Under the aware rule the vehicle flies each plan's own end yaw (PlanResult::yaw): the true
// heading turns from the start's to the plan's 1.2 rad by the blend and stays there.
TEST(SimClosedLoop, AnAwareYawFlightTurnsToThePlansEndYaw) {
  const World w = MakeWorld("plane").value();
  SimOptions o = ShortOptions(w);
  o.features.camera.exposure_s = 0.5e-3;
  o.max_duration_s = 4.0;
  o.yaw_mode = core::YawMode::kAware;
  constexpr double kEndYaw = 1.2;
  const PlannerFn scripted = [&](const PlanRequest& q) {
    PlanResult p;
    const core::VehicleState& e = q.estimated_state;
    if (q.frame == 0) {
      p.ok = true;
      p.trajectory = core::Trajectory::MinJerk(e.p, e.v, e.a, e.p + Vec3(2.0, 0.5, 0.0), 3.0);
      p.yaw.end = kEndYaw;
    } else {
      p.status = "kept";
    }
    return p;
  };
  const RunResult r = RunOnce(w, o, scripted, 0).value();
  ASSERT_GT(r.frames.size(), 50u) << ToString(r.metrics.end_reason);
  const double yaw_start = r.frames.front().yaw_true;
  EXPECT_NEAR(std::remainder(yaw_start, 2 * M_PI), 0.0, 0.05);
  // Along the plan the yaw follows the blend ψ₀ + Δ b(t/T); after it, it stays at the end yaw.
  for (const FrameRecord& f : r.frames) {
    if (f.t <= 3.0) {
      EXPECT_NEAR(f.yaw_true, yaw_start + (kEndYaw - yaw_start) * core::YawBlend(f.t / 3.0), 0.03) << f.t;
    } else if (f.t > 3.05) {
      EXPECT_NEAR(std::remainder(f.yaw_true - kEndYaw, 2 * M_PI), 0.0, 0.02) << f.t;
    }
  }
}

// SimOptions::yaw_mode is the rule the planner is asked for (PlanRequest::yaw_mode) and the
// one the vehicle flies: with kFaceVelocity the true heading follows the true direction of
// travel (here a diagonal, then a turn of 115° the other way) instead of facing the goal (+x).
// The direction of travel is the central difference of the true positions of the frames.
TEST(SimClosedLoop, AVelocityYawFlightHeadsAlongItsVelocity) {
  const World w = MakeWorld("plane").value();
  auto fly = [&](core::YawMode mode, double* along_velocity, double* off_velocity) {
    SimOptions o = ShortOptions(w);
    o.features.camera.exposure_s = 0.5e-3;
    o.max_duration_s = 6.0;
    o.yaw_mode = mode;
    const PlannerFn scripted = [&](const PlanRequest& q) {
      EXPECT_EQ(q.yaw_mode, mode);
      PlanResult p;
      const core::VehicleState& e = q.estimated_state;
      if (q.frame == 0 || q.frame == 30) {
        p.ok = true;
        const Vec3 to = q.frame == 0 ? Vec3(2.5, 2.5, 0.0) : Vec3(1.0, -3.0, 0.0);
        p.trajectory = core::Trajectory::MinJerk(e.p, e.v, e.a, e.p + to, 3.0);
      } else {
        p.status = "kept";
      }
      return p;
    };
    const RunResult r = RunOnce(w, o, scripted, 0).value();
    ASSERT_FALSE(r.metrics.vio_failure);
    ASSERT_GT(r.frames.size(), 70u) << ToString(r.metrics.end_reason);
    *along_velocity = 0.0;
    *off_velocity = 0.0;
    int moving = 0;
    for (std::size_t k = 1; k + 1 < r.frames.size(); ++k) {
      const Vec3 d = r.frames[k + 1].p_true - r.frames[k - 1].p_true;
      if (r.frames[k].speed < 0.5) continue;
      ++moving;
      const double error = std::abs(std::remainder(r.frames[k].yaw_true - std::atan2(d.y(), d.x()), 2 * M_PI));
      *along_velocity = std::max(*along_velocity, error);
      *off_velocity += error;
    }
    ASSERT_GT(moving, 50);
    *off_velocity /= moving;
  };
  double largest = 0.0, mean = 0.0;
  fly(core::YawMode::kFaceVelocity, &largest, &mean);
  EXPECT_LT(largest, 0.05) << "the heading follows the velocity";
  fly(core::YawMode::kFaceGoal, &largest, &mean);
  EXPECT_GT(mean, 0.5) << "the goal rule faces the goal, not the velocity";
}

// Each planned frame is counted by what the planner did (closed_loop.h, PlanOutcome), not as
// "ok" or "failed": a kept incumbent is not a missing solution, and a braking trajectory is
// flown but is no new plan.
TEST(SimClosedLoop, TheFramesAreCountedByWhatThePlannerDid) {
  const World w = MakeWorld("plane").value();
  SimOptions o = ShortOptions(w);
  o.max_duration_s = 2.0;
  o.stall_s = 0.0;
  o.runs = 2;
  struct Answer {
    bool ok;
    const char* status;
    PlanOutcome outcome;
  };
  const Answer script[] = {{true, "ok", PlanOutcome::kNewPlan},
                           {false, "kept", PlanOutcome::kIncumbentKept},
                           {true, "braking", PlanOutcome::kBraking},
                           {false, "no_solution", PlanOutcome::kNoSolution},
                           {true, "", PlanOutcome::kNewPlan},
                           {false, "", PlanOutcome::kNoSolution},
                           {false, "goal_reached", PlanOutcome::kOther},
                           {true, "kept", PlanOutcome::kOther}};
  constexpr int kScript = sizeof script / sizeof script[0];
  const PlannerFn fake = [&](const PlanRequest& q) {
    const Answer& a = script[q.frame % kScript];
    PlanResult p;
    p.ok = a.ok;
    p.status = a.status;
    const core::VehicleState& e = q.estimated_state;
    if (a.ok) {
      const bool braking = std::string(a.status) == "braking";
      const Vec3 end = braking ? Vec3(e.p + 0.3 * e.v) : Vec3(e.p + Vec3(1.0, 0.0, 0.0));
      p.trajectory = core::Trajectory::MinJerk(e.p, e.v, e.a, end, braking ? 1.0 : 3.0);
    }
    return p;
  };
  const SimResult sim = RunSimulation(w, o, fake).value();
  PlanCounts all;
  for (const RunResult& r : sim.runs) {
    const RunMetrics& m = r.metrics;
    ASSERT_EQ(m.end_reason, EndReason::kTimeout);
    PlanCounts want;
    for (int k = 0; k + 1 < m.frames; ++k) {
      const Answer& a = script[k % kScript];
      want.Add(a.outcome);
      const std::string status = r.frames[static_cast<std::size_t>(k)].plan_status;
      EXPECT_EQ(status, *a.status ? a.status : (a.ok ? "ok" : "no_solution")) << k;
    }
    EXPECT_EQ(r.frames.back().plan_status, "") << "the last frame ends the run before planning";
    EXPECT_EQ(m.plans.new_plan, want.new_plan);
    EXPECT_EQ(m.plans.incumbent_kept, want.incumbent_kept);
    EXPECT_EQ(m.plans.braking, want.braking);
    EXPECT_EQ(m.plans.no_solution, want.no_solution);
    EXPECT_EQ(m.plans.other, want.other);
    EXPECT_EQ(m.plans.total(), m.frames - 1);
    EXPECT_GT(want.braking, 1);
    EXPECT_GT(want.incumbent_kept, 1);
    all += m.plans;
  }
  EXPECT_EQ(sim.summary.plans.new_plan, all.new_plan);
  EXPECT_EQ(sim.summary.plans.incumbent_kept, all.incumbent_kept);
  EXPECT_EQ(sim.summary.plans.braking, all.braking);
  EXPECT_EQ(sim.summary.plans.no_solution, all.no_solution);
  EXPECT_EQ(sim.summary.plans.other, all.other);
  EXPECT_EQ(sim.summary.plans.total(), sim.runs[0].metrics.frames + sim.runs[1].metrics.frames - 2);
}

TEST(SimClosedLoop, OutcomesFollowTheOkFlagAndTheStatus) {
  auto outcome = [](bool ok, const char* status) {
    PlanResult r;
    r.ok = ok;
    r.status = status;
    return OutcomeOf(r);
  };
  EXPECT_EQ(outcome(true, "ok"), PlanOutcome::kNewPlan);
  EXPECT_EQ(outcome(true, ""), PlanOutcome::kNewPlan);
  EXPECT_EQ(outcome(true, "braking"), PlanOutcome::kBraking);
  EXPECT_EQ(outcome(false, "braking"), PlanOutcome::kOther) << "a braking answer without a trajectory";
  EXPECT_EQ(outcome(false, "kept"), PlanOutcome::kIncumbentKept);
  EXPECT_EQ(outcome(false, "no_solution"), PlanOutcome::kNoSolution);
  EXPECT_EQ(outcome(false, ""), PlanOutcome::kNoSolution);
  EXPECT_EQ(outcome(false, "ok"), PlanOutcome::kOther);
  EXPECT_EQ(outcome(false, "goal_reached"), PlanOutcome::kOther);
  EXPECT_STREQ(ToString(PlanOutcome::kIncumbentKept), "incumbent_kept");
}

// --- planning latency ---------------------------------------------------------------------

// Plans A (2 m ahead in 3 s) at frame 0 and, when turn_at >= 0, B (1 m ahead and 1.5 m to the
// left in 2 s) at frame turn_at; nothing else.
PlannerFn TwoPlans(int turn_at) {
  return [turn_at](const PlanRequest& q) {
    PlanResult p;
    const core::VehicleState& s = q.estimated_state;
    if (q.frame == 0) {
      p.ok = true;
      p.trajectory = core::Trajectory::MinJerk(s.p, s.v, s.a, s.p + Vec3(2.0, 0.0, 0.0), 3.0);
    } else if (q.frame == turn_at) {
      p.ok = true;
      p.trajectory = core::Trajectory::MinJerk(s.p, s.v, s.a, s.p + Vec3(1.0, 1.5, 0.0), 2.0);
    }
    return p;
  };
}

RunResult Fly(const World& w, int latency, const PlannerFn& planner) {
  SimOptions o = ShortOptions(w);
  o.max_duration_s = 2.0;
  o.latency_frames = latency;
  return RunOnce(w, o, planner, 0).value();
}

// The plan of frame 0 reaches the vehicle at frame 1: until then it rests at the start, and
// from then on it flies the plan where its time stamp says, so its velocity is the plan's at
// the same time and its position the start plus the plan's displacement since t_1.
TEST(SimClosedLoop, WithOneFrameOfLatencyAPlanStartsOneFramePeriodLater) {
  const World w = MakeWorld("plane").value();
  const RunResult now = Fly(w, 0, TwoPlans(-1)), late = Fly(w, 1, TwoPlans(-1));
  ASSERT_EQ(now.frames.size(), late.frames.size());
  EXPECT_LT((late.frames[1].p_true - w.start).norm(), 1e-12) << "at the start until frame 1";
  EXPECT_GT((now.frames[1].p_true - w.start).norm(), 1e-4);  // min-jerk from rest: 0.2 mm
  double worst_p = 0.0, worst_v = 0.0;
  for (std::size_t k = 1; k < now.frames.size(); ++k) {
    const Vec3 flown = now.frames[k].p_true - now.frames[1].p_true;  // the plan since t_1
    worst_p = std::max(worst_p, (late.frames[k].p_true - w.start - flown).norm());
    worst_v = std::max(worst_v, std::abs(late.frames[k].speed - now.frames[k].speed));
  }
  EXPECT_LT(worst_p, 1e-12);
  EXPECT_LT(worst_v, 1e-12);
  EXPECT_EQ(late.metrics.plans.new_plan, 1) << "counted at the frame it was planned";
}

TEST(SimClosedLoop, DuringTheLatencyTheVehicleFliesTheOldPlan) {
  const World w = MakeWorld("plane").value();
  const int turn = 6;
  for (int latency : {0, 1, 3}) {
    SCOPED_TRACE("latency " + std::to_string(latency));
    const RunResult straight = Fly(w, latency, TwoPlans(-1)), turned = Fly(w, latency, TwoPlans(turn));
    // B is planned at frame 6 and starts at frame 6 + latency: until then (and at that frame,
    // where the reference is continuous) the two flights are the same; one frame later they
    // are not.
    const std::size_t starts = turn + latency;
    ASSERT_GT(straight.frames.size(), starts + 1);
    for (std::size_t k = 0; k <= starts; ++k)
      EXPECT_LT((turned.frames[k].p_true - straight.frames[k].p_true).norm(), 1e-12) << "frame " << k;
    EXPECT_GT(turned.frames[starts + 1].p_true.y() - straight.frames[starts + 1].p_true.y(), 1e-4);
  }
}

TEST(SimClosedLoop, LatencyOutsideZeroToFifteenFramesIsRejected) {
  const World w = MakeWorld("plane").value();
  SimOptions o = ShortOptions(w);
  for (int bad : {-1, 16}) {
    o.latency_frames = bad;
    const Status s = o.Validate();
    EXPECT_FALSE(s.ok()) << bad;
    EXPECT_NE(s.message().find("latency_frames"), std::string::npos) << s.message();
  }
}

}  // namespace
}  // namespace paplan::sim
