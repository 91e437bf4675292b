#include "paplan/scheduler/planner.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "paplan/core/feasibility.h"
#include "paplan/core/yaw_policy.h"
#include "testing/fake_clock.h"
#include "testing/planner_scenes.h"
#include "testing/sanitized.h"

namespace paplan::scheduler {
namespace {

using core::kPi;
using testing::RoomScene;
using testing::WallStage;

// The dead ends' start: at rest in the room, the goal 8 m straight ahead.
FrameInput AtRestGoalAhead() {
  FrameInput in = RoomScene(5, 0.0);
  in.config.candidates = 256;
  in.state.v = core::Vec3::Zero();
  in.state.a = core::Vec3::Zero();
  in.goal = in.state.p + core::Vec3(8.0, 0.0, 0.0);
  return in;
}

// The state of the followed incumbent at time t (perfect tracking).
void FollowTo(const Incumbent& inc, double t, FrameInput* in) {
  testing::FollowTo(inc.trajectory(), inc.t_start, t, in);
}

TEST(RecedingHorizon, FirstFrameAdoptsTheBestCandidate) {
  FrameInput in = RoomScene(1);
  in.config.candidates = 128;
  WallStage wall(8.0, 0.46);
  RecedingHorizonPlanner planner;
  const StepResult r = planner.Step(in, 0.0, wall).value();
  EXPECT_EQ(r.status, StepStatus::kOk);
  EXPECT_TRUE(r.switched);
  ASSERT_TRUE(planner.incumbent());
  EXPECT_EQ(planner.incumbent()->choice.id, r.frame.best->id);
}

TEST(RecedingHorizon, SwitchesOnlyToAStrictlyLowerTotalCost) {
  FrameInput in = RoomScene(2);
  in.config.candidates = 128;
  WallStage wall(8.0, 0.46);
  RecedingHorizonPlanner planner;
  ASSERT_TRUE(planner.Step(in, 0.0, wall).value().switched);
  int kept = 0, switched = 0;
  double t = 0.0;
  for (int frame = 1; frame <= 6; ++frame) {
    const Incumbent before = *planner.incumbent();
    t += 1.0 / 15.0;
    FollowTo(before, t, &in);
    in.config.seed = 100 + frame;
    const StepResult r = planner.Step(in, t, wall).value();
    ASSERT_TRUE(r.incumbent_rest.has_value());
    EXPECT_TRUE(r.incumbent_verified);
    ASSERT_TRUE(r.frame.best.has_value());
    if (r.switched) {
      ++switched;
      EXPECT_LT(r.frame.best->c_tot, r.incumbent_rest->c_tot);
      EXPECT_EQ(planner.incumbent()->t_start, t);
    } else {
      ++kept;
      EXPECT_GE(r.frame.best->c_tot, r.incumbent_rest->c_tot);
      EXPECT_EQ(planner.incumbent()->choice.id, before.choice.id);
      EXPECT_EQ(planner.incumbent()->t_start, before.t_start);
    }
  }
  std::printf("over 6 frames: %d switches, %d kept\n", switched, kept);
}

TEST(RecedingHorizon, NoSolutionKeepsFollowingTheIncumbentToRest) {
  FrameInput in = RoomScene(3);
  in.config.candidates = 128;
  WallStage open_space(50.0, 0.46);
  RecedingHorizonPlanner planner;
  ASSERT_TRUE(planner.Step(in, 0.0, open_space).value().switched);
  const Incumbent inc = *planner.incumbent();
  // A wall appears right in front: nothing is free, and the incumbent no longer verifies.
  const double t = 0.2;
  FollowTo(inc, t, &in);
  WallStage wall(in.state.p.x() + 0.5, 0.46);
  const StepResult r = planner.Step(in, t, wall).value();
  EXPECT_EQ(r.status, StepStatus::kNoSolution);
  EXPECT_FALSE(r.incumbent_verified);
  EXPECT_FALSE(r.switched);
  ASSERT_TRUE(planner.incumbent());
  EXPECT_EQ(planner.incumbent()->choice.id, inc.choice.id);
  // What is kept ends at rest.
  const core::Trajectory tr = planner.incumbent()->trajectory();
  EXPECT_LT(tr.Velocity(tr.duration()).norm(), 1e-9);
  EXPECT_LT(tr.Acceleration(tr.duration()).norm(), 1e-9);
}

TEST(RecedingHorizon, DetectsTheGoalWithinTheTolerance) {
  FrameInput in = RoomScene(4);
  in.config.candidates = 64;
  in.state.p = in.goal + core::Vec3(0.2, 0.1, 0.0);  // 0.22 m < 0.3 m
  NoCollisionStage free_space;
  RecedingHorizonPlanner planner;
  EXPECT_EQ(planner.Step(in, 0.0, free_space).value().status, StepStatus::kGoalReached);
  in.state.p = in.goal + core::Vec3(0.4, 0.0, 0.0);
  EXPECT_NE(planner.Step(in, 0.0, free_space).value().status, StepStatus::kGoalReached);
}

TEST(RecedingHorizon, TheIncumbentsRestIsTheSameMotion) {
  FrameInput in = RoomScene(5);
  in.config.candidates = 64;
  NoCollisionStage free_space;
  RecedingHorizonPlanner planner;
  ASSERT_TRUE(planner.Step(in, 0.0, free_space).value().switched);
  const Incumbent inc = *planner.incumbent();
  const double t = 0.4;
  FollowTo(inc, t, &in);
  const StepResult r = planner.Step(in, t, free_space).value();
  ASSERT_TRUE(r.incumbent_rest);
  const core::Trajectory rest = r.incumbent_rest->trajectory();
  const core::Trajectory full = inc.trajectory();
  for (double tau = 0; tau < rest.duration(); tau += 0.1)
    EXPECT_LT((rest.Position(tau) - full.Position(t + tau)).norm(), 1e-9);
}

// Boxed in on every side (only vertical motion is free: a shaft): backing off and stepping aside
// fail, and the way out climbs, straight up by 0.6 m.
TEST(RecedingHorizon, ClimbsOutWhenNothingBesideOrBehindClears) {
  class Shaft final : public CollisionStage {
   public:
    bool IsFree(const core::Trajectory& traj, std::uint64_t) override { return Vertical(traj); }
    bool Verify(const core::Trajectory& traj) override { return Vertical(traj); }
    long long pyramids() const override { return 0; }
    static bool Vertical(const core::Trajectory& traj) {
      for (int k = 0; k <= 50; ++k) {
        const core::Vec3 d = traj.Position(traj.duration() * k / 50.0) - traj.Position(0.0);
        if (std::hypot(d.x(), d.y()) > 0.05) return false;
      }
      return true;
    }
  } shaft;
  FrameInput in = AtRestGoalAhead();
  RecedingHorizonPlanner planner;
  const StepResult r = planner.Step(in, 0.0, shaft).value();
  EXPECT_FALSE(r.frame.best.has_value());
  EXPECT_TRUE(r.way_out);
  ASSERT_TRUE(planner.incumbent());
  const core::Trajectory climb = planner.incumbent()->trajectory();
  EXPECT_LT((climb.Position(climb.duration()) - (in.state.p + core::Vec3(0.0, 0.0, 0.6))).norm(), 1e-12);
  EXPECT_LT(climb.Velocity(climb.duration()).norm(), 1e-9);
}

// The same dead end with the yaw as a decision variable (yaw_mode aware): the first way out
// turns in place, 60° off the goal's direction, at no more than the yaw rate limit, so that the
// next frames look elsewhere from where the vehicle rests.
TEST(RecedingHorizon, TurnsInPlaceOutOfADeadEndWhenTheYawIsADecision) {
  FrameInput in = AtRestGoalAhead();
  in.config.yaw_mode = core::YawMode::kAware;
  in.yaw = 0.2;
  WallStage wall(in.state.p.x() + 0.5, 0.46);
  RecedingHorizonPlanner planner;
  const StepResult r = planner.Step(in, 0.0, wall).value();
  EXPECT_FALSE(r.frame.best.has_value());
  EXPECT_TRUE(r.way_out);
  ASSERT_TRUE(planner.incumbent());
  const Choice& turn = planner.incumbent()->choice;
  const core::Trajectory tr = turn.trajectory();
  for (int k = 0; k <= 20; ++k) EXPECT_LT((tr.Position(tr.duration() * k / 20.0) - in.state.p).norm(), 1e-12);
  // 60° to the side the current yaw (0.2 rad) is already on: the shorter turn.
  EXPECT_NEAR(turn.yaw_end, kPi / 3.0, 1e-12);
  const core::YawProfile yaw(tr, in.config.yaw_policy(in.goal), turn.yaw0, turn.yaw_end);
  double psi, rate, peak = 0.0;
  for (int k = 0; k <= 200; ++k) {
    yaw.Evaluate(tr, tr.duration() * k / 200.0, &psi, &rate);
    peak = std::max(peak, std::fabs(rate));
  }
  EXPECT_NEAR(psi, kPi / 3.0, 1e-12);
  EXPECT_LE(peak, in.config.yaw_rate_max);
  EXPECT_GT(peak, 0.5 * in.config.yaw_rate_max);
  std::printf("turn in place: %.2f s, peak yaw rate %.2f rad/s\n", tr.duration(), peak);
}

// A turn in place that would leave too few features in view (fewer than min_visible_features at
// some pose: perception-degenerate) loses the VIO: with k_perc > 0 the way out does not take it.
// Here the only features are on the end wall, 12 m ahead: every turn of 60° or more looks away
// from them, so the way out backs off instead, facing them; the agnostic planner (k_perc = 0),
// which does not see features, turns.
TEST(RecedingHorizon, AWayOutDoesNotTurnTheFeaturesOutOfView) {
  FrameInput in = AtRestGoalAhead();
  in.config.yaw_mode = core::YawMode::kAware;
  std::vector<core::Vec3> end_wall;
  for (const core::Vec3& f : in.features)
    if (f.x() == 12.0) end_wall.push_back(f);
  ASSERT_GE(end_wall.size(), 10u);
  in.features = end_wall;
  WallStage wall(in.state.p.x() + 0.5, 0.46);
  RecedingHorizonPlanner aware;
  ASSERT_TRUE(aware.Step(in, 0.0, wall).value().way_out);
  const Choice& back = aware.incumbent()->choice;
  EXPECT_FALSE(std::isfinite(back.yaw_end));
  EXPECT_LT(back.pf.x(), in.state.p.x() - 0.5);

  in.config.k_perc = 0.0;
  RecedingHorizonPlanner agnostic;
  ASSERT_TRUE(agnostic.Step(in, 0.0, wall).value().way_out);
  EXPECT_TRUE(std::isfinite(agnostic.incumbent()->choice.yaw_end));
}

// At the same dead end again (the way out flown, and back at rest where it began, with nothing
// to follow), the planner takes the next way out, not the same one; the place is a dead end
// (one, however often it is met), and candidates ending within kDeadEndRadius of it cost
// rest_cost more.
TEST(RecedingHorizon, TakesTheNextWayOutAtADeadEndItMetBefore) {
  FrameInput in = AtRestGoalAhead();
  WallStage wall(in.state.p.x() + 0.5, 0.46);
  RecedingHorizonPlanner planner;
  ASSERT_TRUE(planner.Step(in, 0.0, wall).value().way_out);
  const core::Vec3 first = planner.incumbent()->choice.pf;
  planner.Reset();  // back at rest where it began, nothing to follow
  ASSERT_TRUE(planner.Step(in, 1.0, wall).value().way_out);
  const core::Vec3 second = planner.incumbent()->choice.pf;
  EXPECT_GT((second - first).norm(), 0.1);
  planner.Reset();
  in.state.p.y() += 0.1;  // within kWayOutSamePlace: the same dead end
  ASSERT_TRUE(planner.Step(in, 2.0, wall).value().way_out);
  const core::Vec3 third = planner.incumbent()->choice.pf - core::Vec3(0.0, 0.1, 0.0);
  EXPECT_GT((third - first).norm(), 0.1);
  EXPECT_GT((third - second).norm(), 0.1);
  ASSERT_EQ(planner.dead_ends().size(), 1u);
  EXPECT_EQ(planner.dead_ends()[0], AtRestGoalAhead().state.p);
  planner.ForgetDeadEnds();
  EXPECT_TRUE(planner.dead_ends().empty());
}

// The dead-end cost: the frame's best end point, made a dead end, is no longer chosen; the
// new choice ends more than kDeadEndRadius from it, and every evaluated candidate that ends
// within it carries rest_cost (the cost only adds, so the pruning stays exact).
TEST(FramePlanner, ADeadEndCostsTheCandidatesEndingNearIt) {
  FrameInput in = RoomScene(6, 1.0);
  in.config.candidates = testing::CasesUnlessSanitized(512, 256);
  in.record_candidates = true;
  WallStage wall(8.0, 0.46);
  const FrameResult before = PlanFrame(in, wall).value();
  ASSERT_TRUE(before.best.has_value());
  in.dead_ends = {before.best->pf};
  const FrameResult after = PlanFrame(in, wall).value();
  ASSERT_TRUE(after.best.has_value());
  EXPECT_GT((after.best->pf - before.best->pf).norm(), kDeadEndRadius);
  EXPECT_GT(after.best->c_tot, before.best->c_tot);
}

// Facing away from the goal (a way out turned round): under the aware rule each candidate's
// end yaw turns towards the goal's direction only as far as the yaw rate limit allows in its
// duration, so candidates stay feasible (before, a turn of ~π in T ≤ 4 s failed the limit for
// every one) and the yaw comes round over the next replans.
TEST(AwareYaw, FacingAwayFromTheGoalTheCandidatesTurnBackWithinTheRateLimit) {
  FrameInput in = RoomScene(8, 0.0);
  in.config.candidates = 256;
  in.config.yaw_mode = core::YawMode::kAware;
  in.goal = in.state.p + core::Vec3(-8.0, 0.0, 0.0);  // behind the camera, as after a turn round
  NoCollisionStage free_space;
  const FrameResult r = PlanFrame(in, free_space).value();
  ASSERT_TRUE(r.best.has_value());
  EXPECT_GT(r.counters.by_stage[static_cast<int>(core::Stage::kEvaluated)], 100);
  const double reach = 0.95 * in.config.yaw_rate_max * r.best->T / core::kYawBlendPeakRate;
  EXPECT_LE(std::fabs(r.best->yaw_end - in.yaw.angle), reach + 1e-12);
  EXPECT_GT(std::fabs(r.best->yaw_end - in.yaw.angle), 0.5 * reach);  // it does turn towards the goal
}

// Under the aware rule the receding horizon re-checks the yaw being flown (its rest is the same
// quintic, so a turn planned near the yaw-rate limit stays feasible while it is flown), and a
// new plan starts at the incumbent's yaw rate and acceleration: the commanded yaw rate is
// continuous across every replan.
TEST(AwareYaw, ReplansKeepTheYawRateContinuousAndTheRestFeasible) {
  FrameInput in = RoomScene(9, 1.0);
  in.config.candidates = 256;
  in.config.yaw_mode = core::YawMode::kAware;
  in.config.yaw_spread = kPi / 3.0;
  WallStage wall(14.0, 0.46);
  RecedingHorizonPlanner planner;
  ASSERT_TRUE(planner.Step(in, 0.0, wall).value().switched);
  int switches = 0, kept = 0;
  double t = 0.0;
  const int frames = testing::CasesUnlessSanitized(12, 5);  // testing/sanitized.h
  for (int frame = 1; frame <= frames; ++frame) {
    const Incumbent before = *planner.incumbent();
    const core::Trajectory tr = before.trajectory();
    const core::YawProfile flown = before.choice.yaw(in.config.yaw_policy(in.goal));
    t += 1.0 / 15.0;
    FollowTo(before, t, &in);
    double rate_now;
    flown.Evaluate(tr, t - before.t_start, &in.yaw.angle, &rate_now);  // the vehicle flies the yaw too
    const double acc_now = flown.YawAcceleration(t - before.t_start);
    in.config.seed = 200 + frame;
    const StepResult r = planner.Step(in, t, wall).value();
    ASSERT_TRUE(r.incumbent_rest.has_value()) << frame;
    EXPECT_TRUE(r.incumbent_verified) << "frame " << frame << ": the rest of what is flown must stay feasible";
    const Choice& now = planner.incumbent()->choice;
    if (r.switched) {
      ++switches;
      EXPECT_NEAR(now.yaw0.rate, rate_now, 1e-12) << frame;
      EXPECT_NEAR(now.yaw0.acceleration, acc_now, 1e-12) << frame;
      EXPECT_EQ(now.yaw0.angle, in.yaw.angle);
    } else {
      ++kept;
    }
  }
  EXPECT_GT(switches, 0);
  std::printf("aware yaw over %d frames: %d switches, %d kept\n", frames, switches, kept);
}

// The yaw as a decision variable chooses where to look: with every feature on the left wall
// (y = +3 m) and the goal straight ahead, the aware rule's choice ends turned towards the wall
// and its perception cost is lower than the goal-facing rule's best; its end yaw lies within
// yaw_spread of facing the goal from its end point, and no candidate turns faster than the limit.
TEST(AwareYaw, TurnsTheCameraTowardsTheFeatures) {
  FrameInput in = RoomScene(8, 1.0);
  in.features.erase(std::remove_if(in.features.begin(), in.features.end(),
                                   [](const core::Vec3& f) { return f.y() < 2.9; }),
                    in.features.end());
  ASSERT_GT(in.features.size(), 30u);
  in.config.candidates = 512;
  WallStage wall(12.0, 0.46);
  const FrameResult facing_goal = PlanFrame(in, wall).value();
  in.config.yaw_mode = core::YawMode::kAware;
  in.config.yaw_spread = kPi / 3.0;
  const FrameResult aware = PlanFrame(in, wall).value();
  ASSERT_TRUE(facing_goal.best && aware.best);
  const Choice& c = *aware.best;
  const core::Vec3 to_goal = in.goal - c.pf;
  EXPECT_LE(std::fabs(core::WrapAngle(c.yaw_end - std::atan2(to_goal.y(), to_goal.x()))), in.config.yaw_spread + 1e-12);
  EXPECT_GT(c.yaw_end, 0.2);  // turned left, towards the features
  EXPECT_LT(c.c_perc, facing_goal.best->c_perc);
  EXPECT_LE(core::kYawBlendPeakRate * std::fabs(core::WrapAngle(c.yaw_end - c.yaw0.angle)), in.config.yaw_rate_max * c.T);
  EXPECT_TRUE(std::isnan(facing_goal.best->yaw_end));
  std::printf("end yaw %.2f rad; c_perc %.4g (aware) against %.4g (facing the goal)\n", c.yaw_end, c.c_perc,
              facing_goal.best->c_perc);
}

}  // namespace
}  // namespace paplan::scheduler

namespace paplan::scheduler {
namespace {

// On a fake clock (testing/fake_clock.h) that moves 125 µs per collision check and 1.5 ms per
// verification: what follows each frame's search is the safety net's one verification of the
// choice, so its finalize time is 1.5 ms and the margin 1.5 × 1.5 + 0.5 ms, exactly; and each
// search is stopped by its deadline (budget mode, nothing cancels it).
TEST(RecedingHorizon, BudgetModeMeasuresItsMarginFromTheFinalizeTime) {
  FrameInput in = RoomScene(6);
  in.config.budget_ms = 20.0;
  in.config.prune = false;  // every feasible lane reaches the (charged) collision check
  testing::FakeClock clock;
  testing::ChargedStage charged(&clock, std::chrono::microseconds(125), std::chrono::microseconds(1500));
  RecedingHorizonPlanner planner;
  EXPECT_EQ(planner.margin_ms(), kDefaultMarginMs);
  for (int frame = 0; frame < 3; ++frame) {
    SCOPED_TRACE(::testing::Message() << "frame " << frame);
    const long long verifications_before = charged.verifications();
    const StepResult r = planner.Step(in, 0.1 * frame, charged, kernels::Backend::kScalar, clock.now(), {&clock}).value();
    EXPECT_TRUE(r.frame.counters.deadline_hit);
    EXPECT_FALSE(r.frame.counters.cancelled);
    EXPECT_GE(charged.verifications() - verifications_before, 1);
    EXPECT_EQ(r.frame.counters.finalize_ms, 1.5);
    EXPECT_EQ(planner.margin_ms(), 1.5 * 1.5 + 0.5);
  }
}

}  // namespace
}  // namespace paplan::scheduler

namespace paplan::scheduler {
namespace {

// The stop's end point is the free-end-point min-jerk optimum: among trajectories to rest after
// T, no other end point has a smaller jerk integral (checked against neighbours, brute force).
TEST(RecedingHorizon, TheStopEndsWhereTheJerkIntegralIsSmallest) {
  core::VehicleState s;
  s.p = core::Vec3(1.0, -2.0, 1.5);
  s.v = core::Vec3(2.5, 0.7, -0.3);
  s.a = core::Vec3(-1.0, 2.0, 0.5);
  auto jerk_integral = [&](const core::Vec3& pf, double T) {
    const core::Trajectory tr = core::Trajectory::MinJerk(s.p, s.v, s.a, pf, T);
    double J = 0.0;
    const int n = 4000;
    for (int i = 0; i < n; ++i) J += tr.Jerk((i + 0.5) * T / n).squaredNorm() * T / n;
    return J;
  };
  for (const double T : {0.4, 1.0, 2.5}) {
    const Choice stop = StopCandidate(s, 0.0, T);
    const double best = jerk_integral(stop.pf, T);
    for (int axis = 0; axis < 3; ++axis)
      for (const double d : {-0.05, 0.05}) {
        core::Vec3 other = stop.pf;
        other[axis] += d;
        EXPECT_GT(jerk_integral(other, T), best) << "T " << T << " axis " << axis;
      }
    const core::Trajectory tr = stop.trajectory();
    EXPECT_LT(tr.Velocity(T).norm(), 1e-9);
  }
}

// The incumbent stops verifying (a wall appears 1.6 m ahead) and every candidate of the frame
// collides: the planner switches to a verified stop short of the wall instead of flying on.
TEST(RecedingHorizon, BrakesOnAVerifiedStopWhenTheIncumbentFailsAndNothingIsFree) {
  FrameInput in = RoomScene(3, 1.5);
  in.config.candidates = 128;
  WallStage open_space(50.0, 0.46);
  RecedingHorizonPlanner planner;
  ASSERT_TRUE(planner.Step(in, 0.0, open_space).value().switched);
  const Incumbent inc = *planner.incumbent();
  const double t = 0.2;
  FollowTo(inc, t, &in);
  WallStage wall(in.state.p.x() + 1.6, 0.46);
  const StepResult r = planner.Step(in, t, wall).value();
  EXPECT_FALSE(r.incumbent_verified);
  EXPECT_FALSE(r.frame.best.has_value());
  EXPECT_EQ(r.status, StepStatus::kBraking);
  std::printf("stop: %.2f s from %.2f m/s\n", planner.incumbent()->choice.T, in.state.v.norm());
  EXPECT_TRUE(r.switched);
  ASSERT_TRUE(planner.incumbent());
  const core::Trajectory stop = planner.incumbent()->trajectory();
  EXPECT_LT(WallStage::MaxX(stop) + 0.46, in.state.p.x() + 1.6);  // verified by the stage's own test
  EXPECT_LT(stop.Velocity(stop.duration()).norm(), 1e-9);
  EXPECT_EQ(stop.Position(0.0), in.state.p);
  // The gentlest stop that is feasible and free: every longer one fails one of the two.
  for (const double T : kStopDurations) {
    if (T <= stop.duration() + 1e-12) continue;
    const core::Trajectory longer = StopCandidate(in.state, in.yaw.angle, T).trajectory();
    const bool feasible = core::CheckInputFeasibility(longer, in.config.limits) == core::InputFeasibility::kFeasible &&
                          core::MaxSpeed(longer) <= in.config.v_max;
    EXPECT_FALSE(feasible && wall.IsFree(longer, 0)) << "T " << T;
  }
  EXPECT_LT(stop.duration(), kStopDurations[std::size(kStopDurations) - 1]);  // the wall rules the longest out
}

// The way back along the flown path: the vehicle came in along a corridor at 150° from the
// goal's direction (30° off straight back), the only free space, and rests at its end. None of
// the fixed way outs (back off at 135°, 180° or 225°, step aside, 1.5 or 0.8 m, climb) stays in
// it; the cleared balls of the approach (the stage's frame memory) mark the path, and the way out
// goes back to the one about 1.5 m away.
TEST(RecedingHorizon, GoesBackAlongTheFlownPathWhenNoOtherWayOutClears) {
  class Corridor final : public CollisionStage {
   public:
    Corridor(const core::Vec3& end, const core::Vec3& back) : end_(end), back_(back.normalized()) {
      std::vector<core::Vec3> path;
      for (int i = 0; i <= 30; ++i) path.push_back(end_ + 0.1 * i * back_);
      memory_.AddCleared(path, 0.46);
    }
    bool IsFree(const core::Trajectory& traj, std::uint64_t) override {
      for (int k = 0; k <= 50; ++k) {
        const core::Vec3 d = traj.Position(traj.duration() * k / 50.0) - end_;
        const double along = d.dot(back_);
        if (along < -0.05 || along > 3.0 || (d - along * back_).norm() > 0.15) return false;
      }
      return true;
    }
    bool Verify(const core::Trajectory& traj) override { return IsFree(traj, 0); }
    const core::FrameMemory* memory() const override { return &memory_; }
    long long pyramids() const override { return 0; }

   private:
    core::Vec3 end_, back_;
    core::FrameMemory memory_;
  };
  FrameInput in = AtRestGoalAhead();
  const core::Vec3 back(std::cos(5.0 * kPi / 6.0), std::sin(5.0 * kPi / 6.0), 0.0);
  Corridor corridor(in.state.p, back);
  RecedingHorizonPlanner planner;
  const StepResult r = planner.Step(in, 0.0, corridor).value();
  EXPECT_FALSE(r.frame.best.has_value());
  ASSERT_TRUE(r.way_out);
  const core::Vec3 end = planner.incumbent()->choice.pf;
  EXPECT_NEAR((end - in.state.p).norm(), 1.5, 0.2);
  EXPECT_LT(((end - in.state.p) - (end - in.state.p).dot(back) * back).norm(), 1e-9);  // on the path
}

// A dead end: at rest 0.5 m in front of a wall, with the goal beyond it, every candidate
// collides and there is nothing to follow. Rather than hover, the planner backs off (away from
// the goal's direction) on a trajectory the check clears; with way_out off it hovers.
TEST(RecedingHorizon, BacksOffFromADeadEndInsteadOfHovering) {
  FrameInput in = AtRestGoalAhead();
  WallStage wall(in.state.p.x() + 0.5, 0.46);
  RecedingHorizonPlanner planner;
  const StepResult r = planner.Step(in, 0.0, wall).value();
  EXPECT_FALSE(r.frame.best.has_value());
  EXPECT_TRUE(r.way_out);
  EXPECT_TRUE(r.switched);
  EXPECT_EQ(r.status, StepStatus::kOk);
  ASSERT_TRUE(planner.incumbent());
  const core::Trajectory back = planner.incumbent()->trajectory();
  EXPECT_LT(back.Position(back.duration()).x(), in.state.p.x() - 0.5);
  EXPECT_TRUE(wall.IsFree(back, 0));
  EXPECT_LT(back.Velocity(back.duration()).norm(), 1e-9);

  in.config.way_out = false;
  RecedingHorizonPlanner hover;
  const StepResult h = hover.Step(in, 0.0, wall).value();
  EXPECT_FALSE(h.way_out);
  EXPECT_EQ(h.status, StepStatus::kNoSolution);
  EXPECT_FALSE(hover.incumbent());
}

}  // namespace
}  // namespace paplan::scheduler

