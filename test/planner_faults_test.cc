// PlannerSession under faults in flight (docs/safety.md, "Faults in flight"): each fault
// class of the contract, on the room scene, checked against what the session must do. Each
// test fails without its handling: the stamps would be planned, the gap and the jump go
// unreported, a lost estimator would be planned from, a blind max_range frame would clear
// everything, a starved frame would choose nothing.
#include "paplan/scheduler/planner_session.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "testing/depth_scenes.h"
#include "testing/planner_scenes.h"

namespace paplan::scheduler {
namespace {

constexpr double kDt = 1.0 / 15.0;

// The room scene of the planner tests seen by a 160×120 depth camera facing a wall 8 m ahead.
struct Scene {
  FrameInput in;
  core::DepthImage depth;
};

Scene MakeScene(std::uint64_t seed) {
  Scene s{testing::RoomScene(seed), {}};
  s.in.camera = testing::RappidsPlanningCamera();
  s.depth = testing::SceneFromFunction(s.in.camera, [](int, int) { return 8.0f; });
  s.in.config.candidates = 256;
  s.in.config.seed = seed;
  return s;
}

// Steps the session n frames from t, the state following the incumbent exactly; returns the
// time of the next frame.
double Fly(PlannerSession& session, const Scene& s, FrameData* frame, double t, int n) {
  for (int k = 0; k < n; ++k) {
    const StepResult r = session.Step(*frame, s.depth, t).value();
    EXPECT_FALSE(r.faults.any()) << "frame at " << t;
    t += kDt;
    if (session.incumbent()) testing::FollowTo(session.incumbent()->trajectory(), session.incumbent()->t_start, t, frame);
  }
  return t;
}

TEST(PlannerFaults, ADuplicateOrOlderStampIsRejectedAndChangesNothing) {
  const Scene s = MakeScene(21);
  PlannerSession with(s.in.config), without(s.in.config);
  FrameData a = s.in, b = s.in;
  double t = Fly(with, s, &a, 0.0, 2);
  Fly(without, s, &b, 0.0, 2);
  const Incumbent before = *with.incumbent();
  const int keyframes = with.memory().keyframes();
  for (const double stamp : {t - kDt, t - 3 * kDt}) {
    const StepResult r = with.Step(a, s.depth, stamp).value();
    EXPECT_EQ(r.status, StepStatus::kRejected);
    EXPECT_FALSE(r.faults.reject_reason.empty());
    EXPECT_EQ(r.faults.reject_reason.rfind("t: ", 0), 0u) << r.faults.reject_reason;
    EXPECT_EQ(r.frame.counters.generated(), 0);
  }
  EXPECT_EQ(with.incumbent()->choice.id, before.choice.id);
  EXPECT_EQ(with.incumbent()->t_start, before.t_start);
  EXPECT_EQ(with.memory().keyframes(), keyframes);
  // The next frame is planned as if the rejected ones never came (the frame index included).
  const StepResult got = with.Step(a, s.depth, t).value();
  const StepResult want = without.Step(b, s.depth, t).value();
  ASSERT_EQ(got.frame.best.has_value(), want.frame.best.has_value());
  if (got.frame.best) {
    EXPECT_EQ(got.frame.best->id, want.frame.best->id);
  }
  EXPECT_FALSE(got.faults.any());
}

TEST(PlannerFaults, AGapIsReportedWhenTheNextFrameArrives) {
  const Scene s = MakeScene(22);
  PlannerSession session(s.in.config);
  FrameData frame = s.in;
  double t = Fly(session, s, &frame, 0.0, 2);
  // No frame for 1 s: the vehicle flew the incumbent (to its end, at rest, if it ended).
  t += 1.0;
  testing::FollowTo(session.incumbent()->trajectory(), session.incumbent()->t_start, t, &frame);
  const StepResult r = session.Step(frame, s.depth, t).value();
  EXPECT_TRUE(r.faults.gap);
  EXPECT_NEAR(r.faults.gap_s, 1.0 + kDt, 1e-9);
  EXPECT_FALSE(r.faults.off_track);  // the vehicle is where the incumbent put it
  EXPECT_NE(r.status, StepStatus::kRejected);
}

// A gust or a jump of the estimate: the state is 0.4 m beside the incumbent. The rest is
// re-planned from the state, whatever is then kept, and the memory is aged by the jump.
TEST(PlannerFaults, AStateOffTheIncumbentIsReplannedFromTheState) {
  const Scene s = MakeScene(23);
  PlannerSession session(s.in.config);
  FrameData frame = s.in;
  const double t = Fly(session, s, &frame, 0.0, 3);
  frame.state.p.y() += 0.4;
  const auto [expected_m, expected_mps] = session.TrackError(frame.state, t);
  EXPECT_NEAR(expected_m, 0.4, 1e-9);
  EXPECT_NEAR(expected_mps, 0.0, 1e-9);
  const StepResult r = session.Step(frame, s.depth, t).value();
  EXPECT_TRUE(r.faults.off_track);
  EXPECT_NEAR(r.faults.track_error_m, 0.4, 1e-9);
  EXPECT_TRUE(r.switched);  // the vehicle must fly something from where it is
  ASSERT_TRUE(session.incumbent().has_value());
  const Incumbent& inc = *session.incumbent();
  const core::Trajectory traj = inc.trajectory();
  EXPECT_LE((traj.Position(t - inc.t_start) - frame.state.p).norm(), 1e-9);
  EXPECT_LE((traj.Velocity(t - inc.t_start) - frame.state.v).norm(), 1e-9);
  EXPECT_DOUBLE_EQ(session.memory().jumped(), 0.4);
  // The frame itself is in the new estimate's terms and is not aged: a ball 0.24 m in front of
  // the wall (8 m ahead) is free in it, and would not be with its radius grown by 0.4 m.
  const core::Vec3 ahead = frame.state.p + core::Vec3(7.3, 0.0, 0.0);
  EXPECT_TRUE(session.memory().BallFree(ahead, s.in.config.radius_plan));
  EXPECT_FALSE(session.memory().BallFree(ahead, s.in.config.radius_plan + 0.4));
  // A velocity off by more than off_track_mps is off track too (a gust), without ageing.
  const double t2 = t + kDt;
  testing::FollowTo(session.incumbent()->trajectory(), session.incumbent()->t_start, t2, &frame);
  frame.state.v.y() += 0.8;
  const StepResult r2 = session.Step(frame, s.depth, t2).value();
  EXPECT_TRUE(r2.faults.off_track);
  EXPECT_NEAR(r2.faults.track_error_mps, 0.8, 1e-9);
  EXPECT_DOUBLE_EQ(session.memory().jumped(), 0.4);
  const Incumbent& inc2 = *session.incumbent();
  EXPECT_LE((inc2.trajectory().Velocity(t2 - inc2.t_start) - frame.state.v).norm(), 1e-9);
}

// Off track with nothing that clears from the state (a blind frame, and the memory, the launch
// ball included, aged past its margin by the jump). Pushed (the velocity is off too): the
// re-planned rest was never cleared, so it is not flown; the vehicle keeps the incumbent it was
// flying (cleared when chosen), and its controller takes it back there. Flying the re-planned
// rest instead is what took gusted vehicles into trunks. Off in position alone (a jump of the
// estimate): the rest translated by the jump is the incumbent's own path in the new estimate's
// terms, and it is flown with the incumbent's certificate.
TEST(PlannerFaults, OffTrackWithNothingClearedKeepsTheClearedPath) {
  Scene s = MakeScene(28);
  s.in.config.depth.invalid = core::InvalidDepthPolicy::kMaxRange;
  const core::DepthImage blind = testing::SceneFromFunction(
      s.in.camera, [](int, int) { return 0.0f; }, core::InvalidDepthPolicy::kMaxRange);
  for (const bool pushed : {true, false}) {
    SCOPED_TRACE(pushed ? "pushed" : "the estimate jumped");
    PlannerSession session(s.in.config);
    FrameData frame = s.in;
    const double t = Fly(session, s, &frame, 0.0, 3);
    const Incumbent before = *session.incumbent();
    const core::Vec3 on_path = before.trajectory().Position(t - before.t_start);
    frame.state.p.y() += 1.0;  // past the launch ball's reach too
    if (pushed) frame.state.v.y() += 1.0;
    const StepResult r = session.Step(frame, blind, t).value();
    EXPECT_TRUE(r.faults.off_track);
    EXPECT_TRUE(r.faults.depth_blind);
    EXPECT_FALSE(r.frame.best.has_value());
    EXPECT_FALSE(r.stop.has_value());
    EXPECT_FALSE(r.incumbent_clear);
    ASSERT_TRUE(session.incumbent().has_value());
    const Incumbent& now = *session.incumbent();
    EXPECT_TRUE(now.cleared);
    if (pushed) {
      EXPECT_FALSE(r.switched);
      EXPECT_FALSE(r.rebased);
      EXPECT_EQ(now.choice.id, before.choice.id);
      EXPECT_EQ(now.t_start, before.t_start);
      EXPECT_EQ(now.choice.p0, before.choice.p0);
    } else {
      EXPECT_TRUE(r.switched);
      EXPECT_TRUE(r.rebased);
      EXPECT_EQ(now.t_start, t);
      EXPECT_EQ(now.odometer, before.odometer);  // the certificate of the cleared path
      EXPECT_LE((now.choice.p0 - frame.state.p).norm(), 1e-12);
      EXPECT_LE((now.choice.pf - (before.choice.pf + (frame.state.p - on_path))).norm(), 1e-12);
      // The same path, translated: every point moved by the jump.
      for (const double tau : {0.0, 0.3, 0.9})
        EXPECT_LE((now.trajectory().Position(tau) - before.trajectory().Position(t - before.t_start + tau) -
                   (frame.state.p - on_path))
                      .norm(),
                  1e-9);
    }
  }
}

TEST(PlannerFaults, ALostEstimatorStopsAndHoldsWithoutSearching) {
  const Scene s = MakeScene(24);
  PlannerSession session(s.in.config);
  FrameData frame = s.in;
  double t = Fly(session, s, &frame, 0.0, 3);
  const int keyframes = session.memory().keyframes();
  for (const bool by_flag : {true, false}) {
    FrameData lost = frame;
    if (by_flag) lost.vio_lost = true;
    else lost.position_std_m = 2.0 * s.in.config.vio_max_std_m;  // its covariance is over the bound
    const StepResult r = session.Step(lost, s.depth, t).value();
    EXPECT_TRUE(r.faults.vio_lost);
    EXPECT_EQ(r.status, StepStatus::kHolding);
    EXPECT_EQ(r.frame.counters.generated(), 0);  // no search
    ASSERT_TRUE(r.stop.has_value());
    EXPECT_TRUE(r.switched);
    ASSERT_TRUE(session.incumbent().has_value());
    // The incumbent is the gentlest verified stop from the state: it ends at rest.
    const core::Trajectory stop = session.incumbent()->trajectory();
    EXPECT_LE((stop.Position(0.0) - lost.state.p).norm(), 1e-12);
    EXPECT_LE(stop.Velocity(stop.duration()).norm(), 1e-9);
    EXPECT_EQ(session.incumbent()->choice.T, kStopDurations[std::size(kStopDurations) - 1]);
    t += kDt;
    testing::FollowTo(session.incumbent()->trajectory(), session.incumbent()->t_start, t, &frame);
  }
  // A lost frame's pose is not remembered; back from the loss, the memory from before is aged
  // past use (its drift bound grows by radius_plan).
  EXPECT_EQ(session.memory().keyframes(), keyframes);
  EXPECT_EQ(session.memory().jumped(), 0.0);
  const StepResult back = session.Step(frame, s.depth, t).value();
  EXPECT_FALSE(back.faults.vio_lost);
  EXPECT_NE(back.status, StepStatus::kHolding);
  EXPECT_DOUBLE_EQ(session.memory().jumped(), s.in.config.radius_plan);
  EXPECT_TRUE(session.memory().BallFree(frame.state.p + core::Vec3(7.3, 0.0, 0.0), s.in.config.radius_plan));
}

// All-invalid depth under max_range (every hole an obstacle 20 m away: free space up to it).
TEST(PlannerFaults, ABlindFrameClearsNothingOfItsOwn) {
  Scene s = MakeScene(25);
  s.in.config.depth.invalid = core::InvalidDepthPolicy::kMaxRange;
  const core::DepthImage blind = testing::SceneFromFunction(
      s.in.camera, [](int, int) { return 0.0f; }, core::InvalidDepthPolicy::kMaxRange);
  ASSERT_EQ(blind.valid_fraction(), 0.0);
  ASSERT_EQ(blind.policy().invalid, core::InvalidDepthPolicy::kMaxRange);
  PlannerSession session(s.in.config);
  const StepResult r = session.Step(s.in, blind, 0.0).value();
  EXPECT_TRUE(r.faults.depth_blind);
  EXPECT_EQ(r.faults.depth_valid, 0.0);
  // Its holes are obstacles at invalid_depth_m (0.5 m): nothing that leaves the launch ball
  // passes the frame's pyramids.
  EXPECT_EQ(r.frame.counters.evaluated(), 0);
  EXPECT_GT(r.frame.counters.colliding(), 0);
  // The same image with the fault rule off (min_valid_depth 0) would be free to 20 m.
  core::PlannerConfig off = s.in.config;
  off.min_valid_depth = 0.0;
  PlannerSession unchecked(off);
  const StepResult u = unchecked.Step(s.in, blind, 0.0).value();
  EXPECT_FALSE(u.faults.depth_blind);
  EXPECT_GT(u.frame.counters.evaluated(), 0);
}

// Fewer features than min_visible_features everywhere (a white wall): every collision-free
// candidate is perception-degenerate. The aware planner ranks them without perception.
TEST(PlannerFaults, FeatureStarvationFallsBackToTheCostWithoutPerception) {
  Scene s = MakeScene(26);
  s.in.features.resize(3);  // min_visible_features is 6
  PlannerSession session(s.in.config);
  const StepResult r = session.Step(s.in, s.depth, 0.0).value();
  EXPECT_EQ(r.frame.counters.evaluated(), 0);
  EXPECT_GT(r.frame.counters.perception_degenerate(), 0);
  EXPECT_TRUE(r.faults.starved);
  EXPECT_TRUE(r.frame.starved);
  ASSERT_TRUE(r.frame.best.has_value());
  EXPECT_EQ(r.frame.best->c_tot, r.frame.best->c_speed);
  EXPECT_TRUE(r.switched);
  // Without the fallback nothing is chosen, and the vehicle hovers with no features in view.
  core::PlannerConfig off = s.in.config;
  off.starved_fallback = false;
  PlannerSession without(off);
  const StepResult w = without.Step(s.in, s.depth, 0.0).value();
  EXPECT_FALSE(w.frame.best.has_value());
  EXPECT_FALSE(w.faults.starved);
  // The fallback's choice is the least c_speed among the degenerate ones that verify: the
  // perception-agnostic planner's, when every candidate is degenerate.
  core::PlannerConfig agnostic = s.in.config;
  agnostic.k_perc = 0.0;
  PlannerSession baseline(agnostic);
  const StepResult b = baseline.Step(s.in, s.depth, 0.0).value();
  ASSERT_TRUE(b.frame.best.has_value());
  EXPECT_EQ(r.frame.best->id, b.frame.best->id);
  EXPECT_EQ(r.frame.best->c_speed, b.frame.best->c_speed);
}

TEST(PlannerFaults, ANonFiniteTimeIsAnErrorThatNamesT) {
  const Scene s = MakeScene(27);
  PlannerSession session(s.in.config);
  const auto r = session.Step(s.in, s.depth, std::numeric_limits<double>::quiet_NaN());
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message().rfind("t: ", 0), 0u) << r.status().message();
}

}  // namespace
}  // namespace paplan::scheduler
