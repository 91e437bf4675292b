#include "paplan/core/feasibility.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "paplan/core/flatness.h"
#include "testing/random_trajectories.h"

namespace paplan::core {
namespace {

struct Sampled {
  double f_min = 1e9, f_max = 0.0, w_max = 0.0, speed_max = 0.0, z_min = 1e9;
  double tilt_max = 0.0;  // rad: the angle of the body z axis from vertical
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
    s.tilt_max = std::max(s.tilt_max, std::acos(std::clamp(fs.R_WB(2, 2), -1.0, 1.0)));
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

// The tilt limit is exact: against the body z axis of dense sampling (its attitude from
// flatness, not the test's polynomial), every accepted trajectory stays within the limit and
// every rejected one leaves it, up to what 4000 samples can miss. Limits are drawn round each
// trajectory's own sampled tilt so that both verdicts occur, and at 90° nothing is rejected.
TEST(TiltLimit, WithinTiltLimitIsExactAgainstTheSampledAttitude) {
  std::mt19937_64 rng(79);
  std::uniform_real_distribution<double> u(0.8, 1.25);
  int accepted = 0, rejected = 0;
  for (int i = 0; i < 1000; ++i) {
    const Trajectory tr = testing::RandomTrajectory(rng);
    const Sampled s = Sample(tr, 4000);
    EXPECT_TRUE(WithinTiltLimit(tr, 0.5 * kPi)) << "trial " << i << ": 90° is no limit";
    if (!(s.f_min > 0.1) || s.tilt_max > 1.4) continue;  // near zero thrust the tilt is undefined
    const double limit = s.tilt_max * u(rng);
    if (WithinTiltLimit(tr, limit)) {
      ++accepted;
      EXPECT_LE(s.tilt_max, limit + 1e-9) << "trial " << i;
    } else {
      ++rejected;
      EXPECT_GT(s.tilt_max, limit * (1.0 - 1e-4)) << "trial " << i;
    }
  }
  EXPECT_GT(accepted, 200);
  EXPECT_GT(rejected, 200);
}

TEST(TiltLimit, RejectsAThrustThatPointsDownAtTheStart) {
  // Accelerating downward at more than g: the thrust points down, whatever the limit.
  const Trajectory tr = Trajectory::MinJerk(Vec3(0, 0, 5), Vec3::Zero(), Vec3(0, 0, -15), Vec3(0, 0, 4), 2.0);
  EXPECT_FALSE(WithinTiltLimit(tr, 80.0 * kPi / 180.0));
  EXPECT_TRUE(WithinTiltLimit(tr, 0.5 * kPi));
}

}  // namespace
}  // namespace paplan::core
