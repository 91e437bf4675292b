// CandidateBatch: SoA layout promises and exact round trips (SPEC §8, docs/kernels.md).
#include "paplan/core/candidate_batch.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>

#include "paplan/kernels/perception_reference.h"

namespace paplan::core {
namespace {

constexpr int W = CandidateBatch::kLaneMultiple;

bool Aligned(const void* p) { return reinterpret_cast<std::uintptr_t>(p) % CandidateBatch::kAlignment == 0; }

// One candidate's inputs, drawn one value per statement (the order of draws inside one
// expression is unspecified, and the replay below must repeat it).
struct Draw {
  Vec3 p0, v0, a0, pf;
  double T, yaw0;
};
Draw NextDraw(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto v3 = [&] {
    const double x = u(rng), y = u(rng);
    return Vec3(x, y, u(rng));
  };
  Draw d;
  d.p0 = v3() + Vec3(0, 0, 1);
  d.v0 = 2.0 * v3();
  d.a0 = 3.0 * v3();
  d.pf = d.p0 + 3.0 * v3();
  d.T = 2.5 + 1.5 * u(rng);
  d.yaw0 = u(rng);
  return d;
}

void AddRandom(CandidateBatch* b, std::mt19937_64& rng, int n) {
  for (int i = 0; i < n; ++i) {
    const Draw d = NextDraw(rng);
    b->Add(d.p0, d.v0, d.a0, d.pf, d.T, d.yaw0, static_cast<std::uint64_t>(100 + i));
  }
}

TEST(CandidateBatch, ColumnsAre64ByteAlignedAndPaddedToTheWidestLaneCount) {
  std::mt19937_64 rng(1);
  for (int n : {0, 1, W - 1, W, W + 1, 8 * W + 2}) {
    CandidateBatch b(Vec3(5, 0, 1));
    AddRandom(&b, rng, n);
    EXPECT_EQ(b.size(), n);
    EXPECT_EQ(b.padded_size() % W, 0);
    EXPECT_GE(b.padded_size(), n);
    EXPECT_LT(b.padded_size() - n, W);
    for (int a = 0; a < 3; ++a)
      for (int k = 0; k < 6; ++k) EXPECT_TRUE(Aligned(b.coeff(a, k)));
    for (const void* p : {static_cast<const void*>(b.T()), static_cast<const void*>(b.pf(2)),
                          static_cast<const void*>(b.yaw0()), static_cast<const void*>(b.hold_begin(0)),
                          static_cast<const void*>(b.hold_sin(CandidateBatch::kMaxYawHolds - 1)),
                          static_cast<const void*>(b.hold_count()), static_cast<const void*>(b.id()),
                          static_cast<const void*>(b.stage()), static_cast<const void*>(b.c_perc()),
                          static_cast<const void*>(b.c_speed()), static_cast<const void*>(b.c_tot())})
      EXPECT_TRUE(Aligned(p));
  }
}

TEST(CandidateBatch, PaddingLanesAreAVehicleAtRestThatNothingCounts) {
  std::mt19937_64 rng(2);
  CandidateBatch b(Vec3(5, 0, 1));
  AddRandom(&b, rng, 3);
  for (int lane = b.size(); lane < b.padded_size(); ++lane) {
    EXPECT_FALSE(b.IsReal(lane));
    EXPECT_EQ(b.stage()[lane], Stage::kPadding);
    EXPECT_EQ(b.T()[lane], 1.0);
    for (int a = 0; a < 3; ++a)
      for (int k = 0; k < 6; ++k) EXPECT_EQ(b.coeff(a, k)[lane], 0.0);
    // The yaw is held over the whole duration, so no kernel normalises a zero vector.
    EXPECT_EQ(b.hold_count()[lane], 1);
    EXPECT_LE(b.hold_begin(0)[lane], 0.0);
    EXPECT_GE(b.hold_end(0)[lane], 1.0);
    EXPECT_TRUE(std::isinf(b.c_perc()[lane]));
    EXPECT_TRUE(std::isinf(b.c_tot()[lane]));
  }
  EXPECT_EQ(b.Count(Stage::kPending), 3);
  EXPECT_EQ(b.Count(Stage::kPadding), 0);  // Count looks at real lanes only
  // Reset turns the old real lanes back into padding.
  b.Reset(Vec3(1, 1, 1));
  EXPECT_EQ(b.size(), 0);
  EXPECT_EQ(b.stage()[0], Stage::kPadding);
  EXPECT_EQ(b.T()[2], 1.0);
}

TEST(CandidateBatch, RebuildsEachLanesTrajectoryBitForBit) {
  std::mt19937_64 rng(3);
  CandidateBatch b(Vec3(4, -1, 1));
  AddRandom(&b, rng, 3 * W + 5);  // grows past the initial capacity twice
  std::mt19937_64 replay(3);
  for (int i = 0; i < b.size(); ++i) {
    const Draw dr = NextDraw(replay);
    const Vec3 &p0 = dr.p0, &v0 = dr.v0, &a0 = dr.a0, &pf = dr.pf;
    const double T = dr.T, yaw0 = dr.yaw0;
    const Trajectory want = Trajectory::MinJerk(p0, v0, a0, pf, T);
    const Trajectory got = b.trajectory(i);
    for (int a = 0; a < 3; ++a)
      for (int k = 0; k < 6; ++k) {
        EXPECT_EQ(got.c(a, k), want.c(a, k)) << "lane " << i;
        EXPECT_EQ(b.coeff(a, k)[i], want.c(a, k)) << "lane " << i;
      }
    EXPECT_EQ(got.duration(), T);
    EXPECT_EQ(b.a0(i), a0);
    EXPECT_EQ(b.yaw0()[i], yaw0);
    EXPECT_EQ(b.id()[i], static_cast<std::uint64_t>(100 + i));
    EXPECT_EQ(b.c_speed()[i], kernels::SpeedCost(want, b.goal()));
  }
  const CandidateBatch copy = b;
  EXPECT_EQ(copy.size(), b.size());
  EXPECT_EQ(copy.coeff(2, 5)[b.size() - 1], b.coeff(2, 5)[b.size() - 1]);
  EXPECT_NE(copy.coeff(2, 5), b.coeff(2, 5));  // a deep copy
}

TEST(CandidateBatch, StoresTheYawHoldsOfTheYawProfile) {
  // Straight through the goal, and one that starts inside the hold radius.
  const Vec3 goal(2.0, 0.0, 1.0);
  CandidateBatch b(goal, 0.3);
  b.Add(Vec3(0, 0, 1), Vec3(1, 0, 0), Vec3::Zero(), Vec3(4, 0.05, 1), 3.0, 0.4, 0);
  b.Add(Vec3(2.1, 0, 1), Vec3::Zero(), Vec3::Zero(), Vec3(4, 2, 1), 2.0, 0.7, 1);
  for (int i = 0; i < 2; ++i) {
    const YawProfile yaw = b.yaw_profile(i);
    ASSERT_EQ(b.hold_count()[i], static_cast<int>(yaw.holds().size()));
    ASSERT_GE(b.hold_count()[i], 1);
    for (int h = 0; h < b.hold_count()[i]; ++h) {
      const auto& want = yaw.holds()[static_cast<std::size_t>(h)];
      EXPECT_EQ(b.hold_begin(h)[i], want.begin);
      EXPECT_EQ(b.hold_end(h)[i], want.end);
      EXPECT_DOUBLE_EQ(b.hold_cos(h)[i], std::cos(want.yaw));
      EXPECT_DOUBLE_EQ(b.hold_sin(h)[i], std::sin(want.yaw));
    }
    // Unused slots are empty intervals.
    for (int h = b.hold_count()[i]; h < CandidateBatch::kMaxYawHolds; ++h) EXPECT_GT(b.hold_begin(h)[i], b.hold_end(h)[i]);
  }
  EXPECT_EQ(b.hold_begin(0)[1], 0.0);
  EXPECT_DOUBLE_EQ(b.hold_cos(0)[1], std::cos(0.7));  // the current yaw is held
}

TEST(CandidateBatch, StoresTheYawModeParametersAndHoldsOfItsPolicy) {
  YawPolicy policy;
  policy.mode = YawMode::kFaceVelocity;
  policy.goal = Vec3(2.0, 0.0, 1.0);
  CandidateBatch b(policy);
  EXPECT_EQ(b.goal(), policy.goal);
  // From a hover (held at the current yaw, then at the direction of travel when it stops), and
  // a fast one that only stops at the end.
  b.Add(Vec3(0, 0, 1), Vec3::Zero(), Vec3::Zero(), Vec3(4, 1, 1), 3.0, 0.4, 0);
  b.Add(Vec3(0, 0, 1), Vec3(2, 1, 0), Vec3::Zero(), Vec3(4, 2, 1), 2.0, 0.7, 1);
  for (int i = 0; i < 2; ++i) {
    const YawProfile yaw = b.yaw_profile(i);
    EXPECT_EQ(yaw.mode(), YawMode::kFaceVelocity);
    EXPECT_EQ(b.yaw_mode()[i], YawMode::kFaceVelocity);
    for (int k = 0; k < kYawParams; ++k) EXPECT_EQ(b.yaw_param(k)[i], yaw.lane_params()[static_cast<std::size_t>(k)]);
    ASSERT_EQ(b.hold_count()[i], static_cast<int>(yaw.holds().size()));
    for (int h = 0; h < b.hold_count()[i]; ++h) {
      EXPECT_EQ(b.hold_begin(h)[i], yaw.holds()[static_cast<std::size_t>(h)].begin);
      EXPECT_EQ(b.hold_end(h)[i], yaw.holds()[static_cast<std::size_t>(h)].end);
    }
    EXPECT_EQ(b.hold_end(b.hold_count()[i] - 1)[i], HUGE_VAL);  // at rest at the end, held past T
  }
  EXPECT_EQ(b.hold_count()[0], 2);
  EXPECT_EQ(b.hold_begin(0)[0], 0.0);
  EXPECT_DOUBLE_EQ(b.hold_cos(0)[0], std::cos(0.4));
  EXPECT_EQ(b.hold_count()[1], 1);
  // A copy keeps the modes; padding lanes face the origin's goal with the yaw held.
  const CandidateBatch copy = b;
  EXPECT_EQ(copy.yaw_mode()[1], YawMode::kFaceVelocity);
  EXPECT_EQ(copy.yaw_policy().mode, YawMode::kFaceVelocity);
  for (int lane = b.size(); lane < b.padded_size(); ++lane) {
    EXPECT_EQ(b.yaw_mode()[lane], YawMode::kFaceGoal);
    EXPECT_EQ(b.hold_count()[lane], 1);
  }
  // Back to the goal rule: the lanes carry the goal as their parameters.
  b.Reset(policy.goal, 0.3);
  EXPECT_EQ(b.yaw_policy().mode, YawMode::kFaceGoal);
  b.Add(Vec3(0, 0, 1), Vec3(1, 0, 0), Vec3::Zero(), Vec3(4, 0.05, 1), 3.0, 0.4, 0);
  EXPECT_EQ(b.yaw_mode()[0], YawMode::kFaceGoal);
  EXPECT_EQ(b.yaw_param(0)[0], 2.0);
  EXPECT_EQ(b.yaw_param(1)[0], 0.0);
  EXPECT_EQ(b.yaw_mode()[1], YawMode::kFaceGoal);  // the dropped lane is padding again
}

TEST(CandidateBatch, TotalCostFollowsSpec7ForRealLanesOnly) {
  CandidateBatch b(Vec3(10, 0, 1));
  b.Add(Vec3(0, 0, 1), Vec3::Zero(), Vec3::Zero(), Vec3(3, 0, 1), 2.0, 0.0, 0);
  b.Add(Vec3(0, 0, 1), Vec3::Zero(), Vec3::Zero(), Vec3(2, 1, 1), 2.0, 0.0, 1);
  b.c_perc()[0] = 0.02;
  b.UpdateTotalCost(100.0);
  EXPECT_DOUBLE_EQ(b.c_tot()[0], 100.0 * 0.02 + b.c_speed()[0]);
  EXPECT_TRUE(std::isinf(b.c_tot()[1]));  // c_perc still +∞
  b.UpdateTotalCost(0.0);                 // k_perc = 0: the RAPPIDS baseline
  EXPECT_EQ(b.c_tot()[1], b.c_speed()[1]);
  EXPECT_TRUE(std::isinf(b.c_tot()[2]));  // padding
  EXPECT_STREQ(ToString(Stage::kPerceptionDegenerate), "perception_degenerate");
}

}  // namespace
}  // namespace paplan::core
