#include "paplan/core/feasibility.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "paplan/core/flatness.h"
#include "testing/random_trajectories.h"

namespace paplan::core {
namespace {

struct Sampled {
  double f_min = 1e9, f_max = 0.0, w_max = 0.0, speed_max = 0.0, z_min = 1e9;
};

// Dense sampling oracle. ω here is the roll/pitch rate (p, q): the part Mueller's ‖j‖/f bound
// covers. It is yaw-independent: p² + q² = ‖h‖² with h = (j − (z_B·j) z_B)/f.
Sampled Sample(const Trajectory& tr, int n) {
  Sampled s;
  const YawProfile yaw(tr, Vec3(100, 0, 0), 0.0);
  for (int i = 0; i <= n; ++i) {
    const double t = tr.duration() * i / n;
    const FlatState fs = EvaluateFlat(tr, yaw, t);
    s.f_min = std::min(s.f_min, fs.thrust);
    s.f_max = std::max(s.f_max, fs.thrust);
    s.w_max = std::max(s.w_max, std::hypot(fs.omega.x(), fs.omega.y()));
    s.speed_max = std::max(s.speed_max, fs.velocity.norm());
    s.z_min = std::min(s.z_min, fs.position.z());
  }
  return s;
}

TEST(InputFeasibility, NeverAcceptsWhatDenseSamplingRejects) {
  std::mt19937_64 rng(20261213);
  InputLimits lim;
  lim.f_min = 5.0;
  lim.f_max = 30.0;
  lim.w_max = 3.0;  // tight, so that the rate test matters
  int feasible = 0, sampled_ok = 0, conservative = 0, indeterminable = 0;
  const int kTrials = 2000;
  testing::TrajectoryDraw draw;
  draw.max_accel = 8.0;
  draw.max_speed = 4.0;
  for (int i = 0; i < kTrials; ++i) {
    const Trajectory tr = testing::RandomTrajectory(rng, draw);
    const InputFeasibility verdict = CheckInputFeasibility(tr, lim);
    const Sampled s = Sample(tr, 2000);
    const bool ok = s.f_min >= lim.f_min && s.f_max <= lim.f_max && s.w_max <= lim.w_max;
    sampled_ok += ok;
    if (verdict == InputFeasibility::kFeasible) {
      ++feasible;
      EXPECT_TRUE(ok) << "seed 20261213 trial " << i << ": accepted but sampling finds f in [" << s.f_min << ", "
                      << s.f_max << "], |w_xy| " << s.w_max;
    } else if (ok) {
      ++conservative;
    }
    indeterminable += verdict == InputFeasibility::kIndeterminable;
  }
  std::printf("input feasibility on %d random trajectories: %d accepted, %d feasible by sampling, "
              "%d conservative rejections (%.1f%% of sampled-feasible), %d indeterminable\n",
              kTrials, feasible, sampled_ok, conservative, 100.0 * conservative / std::max(1, sampled_ok),
              indeterminable);
  // Both outcomes must occur, or the test is not exercising anything.
  EXPECT_GT(feasible, kTrials / 10);
  EXPECT_LT(feasible, kTrials);
}

TEST(InputFeasibility, RejectsThrustBelowTheMinimumAndAboveTheMaximum) {
  InputLimits lim;
  // A drop: accelerate downwards at nearly g, thrust near zero.
  const Trajectory drop = Trajectory::MinJerk(Vec3(0, 0, 5), Vec3::Zero(), Vec3(0, 0, -9.0), Vec3(0, 0, 0), 1.0);
  EXPECT_EQ(CheckInputFeasibility(drop, lim), InputFeasibility::kInfeasible);
  const Trajectory punch = Trajectory::MinJerk(Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3(0, 0, 20), 1.0);
  EXPECT_EQ(CheckInputFeasibility(punch, lim), InputFeasibility::kInfeasible);
  const Trajectory gentle = Trajectory::MinJerk(Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3(1, 0, 0), 3.0);
  EXPECT_EQ(CheckInputFeasibility(gentle, lim), InputFeasibility::kFeasible);
}

TEST(SpeedLimit, MaxSpeedIsExactAgainstDenseSampling) {
  std::mt19937_64 rng(77);
  for (int i = 0; i < 1000; ++i) {
    const Trajectory tr = testing::RandomTrajectory(rng);
    const double exact = MaxSpeed(tr);
    const Sampled s = Sample(tr, 4000);
    EXPECT_GE(exact, s.speed_max - 1e-9) << "trial " << i;
    // Sampling at 4000 points is within a tiny fraction of the true maximum.
    EXPECT_LE(exact, s.speed_max * (1.0 + 1e-4) + 1e-9) << "trial " << i;
  }
}

TEST(Floor, MinHeightIsExactAgainstDenseSampling) {
  std::mt19937_64 rng(78);
  for (int i = 0; i < 500; ++i) {
    const Trajectory tr = testing::RandomTrajectory(rng);
    const double exact = MinHeight(tr);
    const Sampled s = Sample(tr, 4000);
    EXPECT_LE(exact, s.z_min + 1e-9);
    EXPECT_GE(exact, s.z_min - 1e-4);
  }
}

}  // namespace
}  // namespace paplan::core
