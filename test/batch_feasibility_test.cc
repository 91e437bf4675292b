// CheckFeasibilityBatch gives exactly the stage codes of the scalar SPEC §4 checks.
//
// The oracle is the scheduler's scalar order: core::MaxSpeed > v_max → kSpeedLimit, else
// core::CheckInputFeasibility != kFeasible → kInfeasibleInput, else !WithinTiltLimit →
// kTiltLimit, else MinHeight < z_floor → kFloor. Candidates range from hover-like to
// aggressive, and the limits are also set exactly at candidates' own extremes so that the
// borderline (scalar fallback) path is exercised.
#include "paplan/kernels/batch_feasibility.h"

#include <gtest/gtest.h>

#include <random>

namespace paplan::kernels {
namespace {

using core::Stage;
using core::Vec3;

Stage ScalarStage(const core::Trajectory& traj, const FeasibilityLimits& lim) {
  if (core::MaxSpeed(traj) > lim.v_max) return Stage::kSpeedLimit;
  if (core::CheckInputFeasibility(traj, lim.input) != core::InputFeasibility::kFeasible) return Stage::kInfeasibleInput;
  if (!core::WithinTiltLimit(traj, lim.tilt_max)) return Stage::kTiltLimit;
  if (lim.has_floor && core::MinHeight(traj) < lim.z_floor) return Stage::kFloor;
  return Stage::kPending;
}

core::CandidateBatch RandomBatch(std::uint64_t seed, int n, double aggression) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto v3 = [&] {
    const double x = u(rng), y = u(rng);
    return Vec3(x, y, u(rng));
  };
  core::CandidateBatch b(Vec3(8, 0, 1.5));
  for (int i = 0; i < n; ++i) {
    const Vec3 p0 = Vec3(0, 0, 1.5) + 0.3 * v3();
    const Vec3 v0 = aggression * 2.0 * v3();
    const Vec3 a0 = aggression * 4.0 * v3();
    const Vec3 pf = p0 + Vec3(2.5, 0, 0) + 1.5 * v3();
    const double T = 1.0 + 1.5 * (1.0 + u(rng)) / aggression;
    b.Add(p0, v0, a0, pf, T, 0.0, static_cast<std::uint64_t>(i));
  }
  return b;
}

void ExpectSameStages(core::CandidateBatch b, const FeasibilityLimits& lim, FeasibilityCounts* total) {
  b.stage()[3] = Stage::kPruned;  // not pending: left alone
  FeasibilityCounts c;
  CheckFeasibilityBatch(&b, lim, &c);
  EXPECT_EQ(b.stage()[3], Stage::kPruned);
  for (int i = 0; i < b.size(); ++i) {
    if (i == 3) continue;
    ASSERT_EQ(b.stage()[i], ScalarStage(b.trajectory(i), lim)) << "lane " << i;
  }
  total->speed_vector += c.speed_vector;
  total->speed_scalar += c.speed_scalar;
  total->input_vector += c.input_vector;
  total->input_scalar += c.input_scalar;
  total->tilt_vector += c.tilt_vector;
  total->tilt_scalar += c.tilt_scalar;
  total->floor_vector += c.floor_vector;
  total->floor_scalar += c.floor_scalar;
}

TEST(BatchFeasibility, GivesTheScalarStageCodesForRandomCandidates) {
  FeasibilityCounts total;
  for (double aggression : {0.5, 1.0, 2.0, 4.0}) {
    for (std::uint64_t seed = 1; seed <= 6; ++seed) {
      SCOPED_TRACE("seed " + std::to_string(seed) + ", aggression " + std::to_string(aggression));
      const core::CandidateBatch b = RandomBatch(seed, 150, aggression);
      FeasibilityLimits lim;
      ExpectSameStages(b, lim, &total);
      lim.has_floor = true;
      lim.z_floor = 1.2;
      lim.v_max = 3.0;
      lim.input.w_max = 5.0;
      ExpectSameStages(b, lim, &total);
      lim.tilt_max = 0.35;  // 20°: rejects the aggressive lanes
      ExpectSameStages(b, lim, &total);
    }
  }
  EXPECT_GT(total.tilt_vector, 10 * total.tilt_scalar);
  const int vec = total.speed_vector + total.input_vector, sca = total.speed_scalar + total.input_scalar;
  std::printf(
      "decided in vector code: speed %d, input %d, tilt %d, floor %d; scalar fallback: speed %d, input %d, tilt %d, "
      "floor %d\n",
      total.speed_vector, total.input_vector, total.tilt_vector, total.floor_vector, total.speed_scalar,
      total.input_scalar, total.tilt_scalar, total.floor_scalar);
  EXPECT_GT(vec, 10 * sca) << "the bounds should decide most lanes";
}

TEST(BatchFeasibility, LimitsAtACandidatesOwnExtremeFallBackToTheScalarVerdict) {
  const core::CandidateBatch b = RandomBatch(42, 40, 2.0);
  FeasibilityCounts total;
  for (int i = 0; i < 8; ++i) {
    const core::Trajectory traj = b.trajectory(i);
    FeasibilityLimits lim;
    lim.v_max = core::MaxSpeed(traj);  // exactly at the limit: the scalar check passes
    lim.has_floor = true;
    lim.z_floor = core::MinHeight(traj);
    lim.input.f_max = 1e3;
    lim.input.w_max = 1e3;
    ExpectSameStages(b, lim, &total);
    // The tilt limit at the candidate's own peak tilt (from the exact excess polynomial's root).
    double lo = 0.0, hi = 0.5 * core::kPi;
    for (int k = 0; k < 60; ++k) {
      const double mid = 0.5 * (lo + hi);
      (core::WithinTiltLimit(traj, mid) ? hi : lo) = mid;
    }
    lim.v_max = 1e3;
    lim.has_floor = false;
    lim.tilt_max = hi;
    ExpectSameStages(b, lim, &total);
  }
  EXPECT_GT(total.speed_scalar, 0);
  EXPECT_GT(total.floor_scalar, 0);
  EXPECT_GT(total.tilt_scalar, 0);
}

TEST(BatchFeasibility, HandlesASingleCandidateAndLeavesPaddingAlone) {
  core::CandidateBatch b(Vec3(5, 0, 1));
  b.Add(Vec3(0, 0, 1), Vec3(1, 0, 0), Vec3::Zero(), Vec3(3, 0, 1), 2.0, 0.0, 0);
  FeasibilityCounts c;
  CheckFeasibilityBatch(&b, FeasibilityLimits{}, &c);
  EXPECT_EQ(b.stage()[0], ScalarStage(b.trajectory(0), FeasibilityLimits{}));
  EXPECT_EQ(b.stage()[1], Stage::kPadding);
  EXPECT_EQ(c.speed_vector + c.speed_scalar, 1);
}

}  // namespace
}  // namespace paplan::kernels
