#include "paplan/core/flatness.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "testing/random_trajectories.h"

namespace paplan::core {
namespace {

// Body rates from finite differences of R_WB(t): vee(Rᵀ Ṙ), with Ṙ by central differences.
Vec3 FiniteDifferenceRates(const Trajectory& tr, const YawProfile& yaw, double t, double h) {
  const Mat3 Rm = EvaluateFlat(tr, yaw, t - h).R_WB;
  const Mat3 Rp = EvaluateFlat(tr, yaw, t + h).R_WB;
  const Mat3 R = EvaluateFlat(tr, yaw, t).R_WB;
  const Mat3 W = R.transpose() * (Rp - Rm) / (2.0 * h);
  return Vee(0.5 * (W - W.transpose()));
}

TEST(Flatness, AttitudeIsARotationAlignedWithThrustAndYaw) {
  std::mt19937_64 rng(11);
  const Vec3 goal(20.0, -5.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    const Trajectory tr = testing::RandomTrajectory(rng);
    const YawProfile yaw(tr, goal, 0.0);
    const FlatState s = EvaluateFlat(tr, yaw, 0.5 * tr.duration());
    EXPECT_LT((s.R_WB.transpose() * s.R_WB - Mat3::Identity()).norm(), 1e-12);
    EXPECT_NEAR(s.R_WB.determinant(), 1.0, 1e-12);
    const Vec3 tau = s.acceleration + Vec3(0, 0, kGravity);
    EXPECT_LT((s.R_WB.col(2) - tau.normalized()).norm(), 1e-12);
    EXPECT_NEAR(s.thrust, tau.norm(), 1e-12);
    // y_B ⟂ x_C = (cos ψ, sin ψ, 0): the body x axis points along the yaw heading.
    EXPECT_NEAR(s.R_WB.col(1).dot(Vec3(std::cos(s.yaw), std::sin(s.yaw), 0)), 0.0, 1e-12);
    EXPECT_GT(s.R_WB.col(0).dot(Vec3(std::cos(s.yaw), std::sin(s.yaw), 0)), 0.0);
  }
}

TEST(Flatness, YawFacesTheGoal) {
  const Trajectory tr = Trajectory::MinJerk(Vec3(0, 0, 1), Vec3(1, 0, 0), Vec3::Zero(), Vec3(3, 2, 1), 2.0);
  const Vec3 goal(10, 10, 1);
  const YawProfile yaw(tr, goal, 0.0);
  for (double t = 0; t <= 2.0; t += 0.25) {
    const FlatState s = EvaluateFlat(tr, yaw, t);
    const Vec3 d = goal - s.position;
    EXPECT_NEAR(s.yaw, std::atan2(d.y(), d.x()), 1e-12);
  }
}

TEST(Flatness, BodyRatesMatchFiniteDifferencesOfAttitude) {
  std::mt19937_64 rng(12);
  const Vec3 goal(15.0, 8.0, 1.5);
  double worst = 0.0;
  for (int i = 0; i < 300; ++i) {
    const Trajectory tr = testing::RandomTrajectory(rng);
    const YawProfile yaw(tr, goal, 0.3);
    for (int k = 1; k < 10; ++k) {
      const double t = tr.duration() * k / 10.0;
      const FlatState s = EvaluateFlat(tr, yaw, t);
      if (s.thrust < 1.0) continue;  // near free fall the attitude is ill-defined
      // h = 2e-6 keeps the O(h² ω³) truncation below 1e-7 even at 25 rad/s.
      const Vec3 fd = FiniteDifferenceRates(tr, yaw, t, 2e-6);
      const double err = (fd - s.omega).norm();
      worst = std::max(worst, err);
      EXPECT_LT(err, 1e-6) << "seed 12 trial " << i << " t " << t << " omega " << s.omega.transpose()
                           << " fd " << fd.transpose();
    }
  }
  RecordProperty("worst_rate_error", std::to_string(worst));
  std::printf("worst body-rate error vs finite differences: %.3g rad/s\n", worst);
}

TEST(Flatness, YawRateMatchesFiniteDifferencesOutsideTheHoldRadius) {
  std::mt19937_64 rng(13);
  const Vec3 goal(12.0, -6.0, 1.0);
  for (int i = 0; i < 100; ++i) {
    const Trajectory tr = testing::RandomTrajectory(rng);
    const YawProfile yaw(tr, goal, 0.0);
    const double t = 0.4 * tr.duration(), h = 1e-6;
    double y0, r0, ym, rm, yp, rp;
    yaw.Evaluate(tr, t, &y0, &r0);
    yaw.Evaluate(tr, t - h, &ym, &rm);
    yaw.Evaluate(tr, t + h, &yp, &rp);
    EXPECT_NEAR((yp - ym) / (2 * h), r0, 1e-6);
  }
}

// A straight pass over the goal: the yaw must freeze on entering the 0.3 m radius, at the value
// it had on the boundary, and resume facing the goal once outside again.
TEST(YawHold, HoldsTheLastValueOutsideTheRadius) {
  const Vec3 goal(2.0, 0.05, 1.0);
  const Trajectory tr = Trajectory::MinJerk(Vec3(0, 0, 1), Vec3(1, 0, 0), Vec3::Zero(), Vec3(4, 0, 1), 3.0);
  const YawProfile yaw(tr, goal, 1.0);
  ASSERT_EQ(yaw.holds().size(), 1u);
  const auto& h = yaw.holds()[0];
  // On the boundary at entry and exit.
  for (double tb : {h.begin, h.end}) {
    const Vec3 d = goal - tr.Position(tb);
    EXPECT_NEAR(std::hypot(d.x(), d.y()), kDefaultYawHoldRadius, 1e-9);
  }
  const Vec3 d_in = goal - tr.Position(h.begin);
  EXPECT_NEAR(h.yaw, std::atan2(d_in.y(), d_in.x()), 1e-12);
  double y, r;
  yaw.Evaluate(tr, 0.5 * (h.begin + h.end), &y, &r);
  EXPECT_EQ(y, h.yaw);
  EXPECT_EQ(r, 0.0);
  // Rates inside the hold are still exact (ψ̇ = 0 there).
  const double t_in = 0.5 * (h.begin + h.end);
  EXPECT_LT((FiniteDifferenceRates(tr, yaw, t_in, 1e-5) - EvaluateFlat(tr, yaw, t_in).omega).norm(), 1e-6);
  // After the exit the yaw faces the goal again (behind the vehicle now).
  yaw.Evaluate(tr, 2.9, &y, &r);
  const Vec3 d_out = goal - tr.Position(2.9);
  EXPECT_NEAR(y, std::atan2(d_out.y(), d_out.x()), 1e-12);
}

TEST(YawHold, StartingInsideTheRadiusKeepsTheCurrentYaw) {
  const Vec3 goal(0.1, 0.0, 1.0);
  const Trajectory tr = Trajectory::MinJerk(Vec3(0, 0, 1), Vec3::Zero(), Vec3::Zero(), Vec3(0.15, 0.05, 1), 2.0);
  const YawProfile yaw(tr, goal, 0.77);
  for (double t = 0; t <= 2.0; t += 0.2) {
    double y, r;
    yaw.Evaluate(tr, t, &y, &r);
    EXPECT_EQ(y, 0.77);
    EXPECT_EQ(r, 0.0);
  }
}

// Oracle: dense sampling of the horizontal distance to the goal. Goals are drawn on the path
// (holds certain), near it and far from it (where the Bézier-box exclusion skips the root
// search), so both ways of deciding "no hold" are checked against the samples.
TEST(YawHold, HoldIntervalsMatchDenseSamplingOfTheDistanceToTheGoal) {
  std::mt19937_64 rng(41);
  std::uniform_real_distribution<double> u(0.0, 1.0), ang(-M_PI, M_PI);
  int with_holds = 0, without = 0;
  for (int trial = 0; trial < 600; ++trial) {
    const Trajectory tr = testing::RandomTrajectory(rng);
    const double T = tr.duration();
    const double offset = (trial % 3 == 0) ? 0.0 : (trial % 3 == 1 ? 0.5 * u(rng) : 5.0 * u(rng));
    const double phi = ang(rng);
    const Vec3 goal = tr.Position(T * u(rng)) + offset * Vec3(std::cos(phi), std::sin(phi), 0.0);
    const double radius = kDefaultYawHoldRadius;
    const YawProfile yaw(tr, goal, 0.0, radius);
    auto held = [&](double t) {
      for (const auto& h : yaw.holds())
        if (t >= h.begin && t <= h.end) return true;
      return false;
    };
    (yaw.holds().empty() ? without : with_holds) += 1;
    for (int i = 0; i <= 2000; ++i) {
      const double t = T * i / 2000.0;
      const Vec3 d = goal - tr.Position(t);
      const double dist = std::hypot(d.x(), d.y());
      if (dist < radius - 1e-6) {
        EXPECT_TRUE(held(t)) << "trial " << trial << " t " << t;
      } else if (dist > radius + 1e-6) {
        EXPECT_FALSE(held(t)) << "trial " << trial << " t " << t;
      }
    }
  }
  EXPECT_GT(with_holds, 150);
  EXPECT_GT(without, 150);
}

TEST(YawHold, ZeroRadiusNeverHolds) {
  const Trajectory tr = Trajectory::MinJerk(Vec3(0, 0, 1), Vec3(1, 0, 0), Vec3::Zero(), Vec3(4, 0, 1), 3.0);
  const YawProfile yaw(tr, Vec3(2, 0.05, 1), 0.0, 0.0);
  EXPECT_TRUE(yaw.holds().empty());
}

TEST(Flatness, AttitudeFromAccelerationMatchesTheFullConstruction) {
  const Vec3 a(1.0, -2.0, 0.5);
  Mat3 R;
  Vec3 w;
  double f;
  AttitudeAndRates(a, Vec3(3, 1, -1), 0.4, 0.2, &R, &w, &f);
  EXPECT_LT((AttitudeFromAcceleration(a, 0.4) - R).norm(), 1e-15);
}

// YawOfAttitude inverts AttitudeAndRates' yaw at any tilt below 90°, where the heading of the
// body x axis does not: at 36–38° of tilt diagonal to x_C the two differ by about 0.17 rad.
TEST(YawOfAttitude, RecoversTheFlatnessYawAtRandomTiltsUpTo80Degrees) {
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  double largest_heading_error = 0.0;
  for (int i = 0; i < 2000; ++i) {
    const double tilt = 80.0 * M_PI / 180.0 * unit(rng);
    const double direction = 2.0 * M_PI * unit(rng);
    const double yaw = M_PI * (2.0 * unit(rng) - 1.0);
    const double thrust = 2.0 + 20.0 * unit(rng);
    const Vec3 z_b(std::sin(tilt) * std::cos(direction), std::sin(tilt) * std::sin(direction), std::cos(tilt));
    const Vec3 a = thrust * z_b - Vec3(0.0, 0.0, kGravity);
    Mat3 R;
    Vec3 w;
    double f;
    AttitudeAndRates(a, Vec3(1.0, -0.5, 0.2), yaw, 0.3, &R, &w, &f);
    ASSERT_LT((R.col(2) - z_b).norm(), 1e-12);
    const double error = std::remainder(YawOfAttitude(R) - yaw, 2.0 * M_PI);
    EXPECT_NEAR(error, 0.0, 1e-12) << "tilt " << tilt << " direction " << direction << " yaw " << yaw;
    EXPECT_LE(std::abs(YawOfAttitude(R)), M_PI);
    // A yaw rotation of the world adds to ψ.
    const Mat3 Rz = Eigen::AngleAxisd(0.4, Vec3::UnitZ()).toRotationMatrix();
    EXPECT_NEAR(std::remainder(YawOfAttitude(Rz * R) - yaw - 0.4, 2.0 * M_PI), 0.0, 1e-12);
    const double heading = std::atan2(R(1, 0), R(0, 0));
    const double heading_error = std::abs(std::remainder(heading - yaw, 2.0 * M_PI));
    if (heading_error > largest_heading_error) largest_heading_error = heading_error;
  }
  EXPECT_GT(largest_heading_error, 0.5) << "the heading of x_B is another angle";
}

}  // namespace
}  // namespace paplan::core
