#include "paplan/core/frame_candidates.h"

#include <gtest/gtest.h>

#include <cmath>

#include "paplan/core/yaw_policy.h"
#include "testing/planner_scenes.h"

namespace paplan::core {
namespace {

using testing::YawedState;

constexpr int kN = 64;

// The end points and durations are the sampler's own draws, seed for seed, under every yaw
// mode (the aware yaw has a stream of its own); only the aware mode has end yaws.
TEST(FrameCandidates, EndPointsAreTheSamplersDrawsUnderEveryYawMode) {
  const Camera cam;
  const VehicleState st = YawedState();
  const Vec3 far_goal = st.p + Vec3(30.0, 0.0, 0.0);  // out of reach: no goal candidates
  for (const YawMode mode : {YawMode::kFaceGoal, YawMode::kFaceVelocity, YawMode::kAware}) {
    PlannerConfig cfg;
    cfg.yaw_mode = mode;
    CandidateDraw draws[kN];
    DrawCandidates({cam, st, 0.6, far_goal}, cfg, 41, 42, true, kN, draws);
    CandidateSampler sampler(cam, st, cfg.sampling, 41, far_goal.z());
    for (int i = 0; i < kN; ++i) {
      const CandidateSample s = sampler.Next();
      EXPECT_EQ(draws[i].pf_W, s.pf_W) << i;
      EXPECT_EQ(draws[i].T, s.T) << i;
      EXPECT_EQ(std::isnan(draws[i].yaw_end), mode != YawMode::kAware) << i;
    }
  }
}

// The frame's first batch ends its first goal_candidates at a goal within reach, T evenly over
// [T_min, T_max]; every other draw is the sampler's, as without them.
TEST(FrameCandidates, TheFirstBatchEndsItsGoalCandidatesAtAGoalWithinReach) {
  const Camera cam;
  const VehicleState st = YawedState();
  const Vec3 goal = st.p + Vec3(2.0, 0.5, 0.0);
  PlannerConfig cfg;
  CandidateDraw first[kN], later[kN];
  DrawCandidates({cam, st, 0.6, goal}, cfg, 7, 8, true, kN, first);
  DrawCandidates({cam, st, 0.6, goal}, cfg, 7, 8, false, kN, later);
  ASSERT_EQ(cfg.goal_candidates, 8);
  for (int i = 0; i < kN; ++i) {
    if (i < cfg.goal_candidates) {
      EXPECT_EQ(first[i].pf_W, goal) << i;
      EXPECT_DOUBLE_EQ(first[i].T, cfg.sampling.T_min + (cfg.sampling.T_max - cfg.sampling.T_min) * i / 7.0) << i;
      EXPECT_NE(later[i].pf_W, goal) << i;
    } else {
      EXPECT_EQ(first[i].pf_W, later[i].pf_W) << i;
      EXPECT_EQ(first[i].T, later[i].T) << i;
    }
  }
}

// Aware end yaws: within yaw_spread of facing the goal from the end point, unless the turn is
// cut to its reach in T (0.95 yaw_rate_max T / 1.875 from the current yaw); with k_perc 0 they
// face the goal (spread 0).
TEST(FrameCandidates, AwareEndYawsStayWithinTheSpreadAndTheReach) {
  const Camera cam;
  const VehicleState st = YawedState();
  const Vec3 goal = st.p + Vec3(8.0, -6.0, 0.0);
  const double yaw = 0.6;
  for (const double k_perc : {30.0, 0.0}) {
    PlannerConfig cfg;
    cfg.yaw_mode = YawMode::kAware;
    cfg.k_perc = k_perc;
    const double spread = k_perc > 0.0 ? cfg.yaw_spread : 0.0;
    CandidateDraw draws[kN];
    DrawCandidates({cam, st, yaw, goal}, cfg, 3, 4, false, kN, draws);
    int cut = 0, spread_out = 0;
    for (int i = 0; i < kN; ++i) {
      const double reach = 0.95 * cfg.yaw_rate_max * draws[i].T / kYawBlendPeakRate;
      const double turn = draws[i].yaw_end - yaw;
      EXPECT_LE(std::fabs(turn), reach + 1e-12) << i;
      const Vec3 d = goal - draws[i].pf_W;
      const double off = std::remainder(draws[i].yaw_end - std::atan2(d.y(), d.x()), 2.0 * kPi);
      if (std::fabs(turn) < reach - 1e-12) {
        EXPECT_LE(std::fabs(off), spread + 1e-12) << i;
        spread_out += std::fabs(off) > 1e-9;
      } else {
        ++cut;
      }
    }
    std::printf("k_perc %g: %d of %d turns cut to their reach, %d off the goal's direction\n", k_perc, cut, kN,
                spread_out);
    if (k_perc == 0.0) {
      EXPECT_EQ(spread_out, 0);
    }
  }
}

}  // namespace
}  // namespace paplan::core
