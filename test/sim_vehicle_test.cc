// Tests of tools/sim/vehicle.cc: perfect tracking, the estimate-to-truth mapping, the lag and
// the incumbent.
#include "sim/vehicle.h"

#include <gtest/gtest.h>

#include <cmath>

namespace paplan::sim {
namespace {

using core::Trajectory;
using core::Vec3;

const Vec3 kGoal(10.0, 2.0, 1.5);

TEST(SimVehicle, HoldsItsStartUntilTheFirstPlan) {
  Vehicle v(VehicleOptions(), Vec3(1.0, 2.0, 1.2), 0.7);
  v.AdvanceTo(3.0);
  EXPECT_EQ(v.state().position, Vec3(1.0, 2.0, 1.2));
  EXPECT_EQ(v.state().velocity, Vec3::Zero());
  EXPECT_NEAR(v.state().yaw, 0.7, 1e-15);
  EXPECT_NEAR(std::atan2(v.state().R_WB(1, 0), v.state().R_WB(0, 0)), 0.7, 1e-12);
  EXPECT_FALSE(v.has_plan());
}

TEST(SimVehicle, TracksAPlanPerfectlyWhenTheEstimateIsExact) {
  const Vec3 start(0.0, 0.0, 1.5);
  Vehicle v(VehicleOptions(), start, 0.2);
  const Trajectory traj = Trajectory::MinJerk(start, Vec3::Zero(), Vec3::Zero(), Vec3(3.0, 1.0, 1.8), 2.5);
  v.Follow(traj, kGoal, 0.3, 0.2);
  const core::YawProfile yaw(traj, kGoal, 0.2);
  for (double t = 0.1; t <= 3.0; t += 0.1) {
    v.AdvanceTo(t);
    const core::FlatState want = core::EvaluateFlat(traj, yaw, std::min(t, 2.5));
    EXPECT_LT((v.state().position - want.position).norm(), 1e-12) << t;
    if (t < 2.5) {
      EXPECT_LT((v.state().velocity - want.velocity).norm(), 1e-12) << t;
      EXPECT_LT((v.state().omega - want.omega).norm(), 1e-9) << t;
      EXPECT_LT((v.state().R_WB - want.R_WB).norm(), 1e-12) << t;
    }
  }
  EXPECT_EQ(v.PlanTimeLeft(), 0.0);
  EXPECT_EQ(v.state().velocity, Vec3::Zero()) << "at rest after the end";
}

TEST(SimVehicle, ExecutesThePlannedMotionFromWhereItTrulyIs) {
  // The VIO believes the vehicle is 0.3 m off and yawed by 0.1 rad: the vehicle flies the
  // planned displacement, rotated by the yaw error, from its true position.
  const Vec3 start(1.0, 1.0, 1.5);
  Vehicle v(VehicleOptions(), start, 0.0);
  const Vec3 p_est = start + Vec3(0.3, -0.2, 0.0);
  const double yaw_est = -0.1;  // true yaw 0
  const Trajectory traj = Trajectory::MinJerk(p_est, Vec3::Zero(), Vec3::Zero(), p_est + Vec3(2.0, 0.0, 0.0), 2.0);
  v.Follow(traj, kGoal, 0.3, yaw_est);
  v.AdvanceTo(2.0);
  const Vec3 moved = v.state().position - start;
  EXPECT_LT((moved - 2.0 * Vec3(std::cos(0.1), std::sin(0.1), 0.0)).norm(), 1e-12) << moved.transpose();
  // The yaw is the planned one plus the same offset.
  const core::YawProfile yaw(traj, kGoal, yaw_est);
  double planned, rate;
  yaw.Evaluate(traj, 1.0, &planned, &rate);
  Vehicle w(VehicleOptions(), start, 0.0);
  w.Follow(traj, kGoal, 0.3, yaw_est);
  w.AdvanceTo(1.0);
  EXPECT_NEAR(w.state().yaw, planned + 0.1, 1e-12);
}

TEST(SimVehicle, AFirstOrderLagTrailsTheReferenceWithConsistentDerivatives) {
  VehicleOptions lagged;
  lagged.lag_s = 0.2;
  const Vec3 start(0.0, 0.0, 1.5);
  const Trajectory traj = Trajectory::MinJerk(start, Vec3::Zero(), Vec3::Zero(), Vec3(4.0, 0.0, 1.5), 3.0);
  Vehicle v(lagged, start, 0.0), ideal(VehicleOptions(), start, 0.0);
  v.Follow(traj, kGoal, 0.3, 0.0);
  ideal.Follow(traj, kGoal, 0.3, 0.0);
  const double h = 1e-3;
  for (double t : {0.5, 1.0, 1.5, 2.0, 2.5}) {
    v.AdvanceTo(t - h);
    const Vec3 before = v.state().position;
    v.AdvanceTo(t);
    const core::FlatState mid = v.state();
    v.AdvanceTo(t + h);
    const Vec3 after = v.state().position;
    ideal.AdvanceTo(t);
    EXPECT_LT(mid.position.x(), ideal.state().position.x()) << "behind the reference at t=" << t;
    // v = (r − p)/τ must be the derivative of the integrated p (central difference, O(h²)).
    EXPECT_LT((mid.velocity - (after - before) / (2 * h)).norm(), 1e-5) << t;
    EXPECT_TRUE(mid.omega.allFinite());
  }
  v.AdvanceTo(8.0);
  EXPECT_LT((v.state().position - Vec3(4.0, 0.0, 1.5)).norm(), 1e-6) << "it settles on the end point";
}

TEST(SimVehicle, TheIncumbentIsTheRestOfThePlanSeenFromTheEstimate) {
  const Vec3 start(0.0, 0.0, 1.5);
  Vehicle v(VehicleOptions(), start, 0.0);
  const Trajectory traj = Trajectory::MinJerk(start, Vec3::Zero(), Vec3::Zero(), Vec3(3.0, 1.0, 1.5), 3.0);
  v.Follow(traj, kGoal, 0.3, 0.0);
  v.AdvanceTo(1.2);
  const core::FlatState& s = v.state();
  Trajectory inc;
  ASSERT_TRUE(v.Incumbent(s.position, s.velocity, s.acceleration, s.yaw, &inc));
  const Trajectory rest = traj.Remainder(1.2);
  EXPECT_NEAR(inc.duration(), rest.duration(), 1e-12);
  for (double t = 0.0; t <= rest.duration(); t += 0.1)
    EXPECT_LT((inc.Position(t) - rest.Position(t)).norm(), 1e-9) << t;
  // Seen from an estimate 0.5 m off, it is the same motion from there.
  Trajectory shifted;
  ASSERT_TRUE(v.Incumbent(s.position + Vec3(0.5, 0.0, 0.0), s.velocity, s.acceleration, s.yaw, &shifted));
  EXPECT_LT((shifted.Position(rest.duration()) - rest.Position(rest.duration()) - Vec3(0.5, 0.0, 0.0)).norm(), 1e-9);
  v.AdvanceTo(5.0);
  EXPECT_FALSE(v.Incumbent(s.position, s.velocity, s.acceleration, s.yaw, &inc)) << "nothing left";
}

TEST(SimVehicle, ANewPlanContinuesFromTheCurrentReference) {
  const Vec3 start(0.0, 0.0, 1.5);
  Vehicle v(VehicleOptions(), start, 0.0);
  v.Follow(Trajectory::MinJerk(start, Vec3::Zero(), Vec3::Zero(), Vec3(3.0, 0.0, 1.5), 3.0), kGoal, 0.3, 0.0);
  v.AdvanceTo(1.0);
  const core::FlatState s = v.state();
  v.Follow(Trajectory::MinJerk(s.position, s.velocity, s.acceleration, Vec3(3.0, 2.0, 1.5), 2.0), kGoal, 0.3, s.yaw);
  EXPECT_LT((v.state().position - s.position).norm(), 1e-12);
  EXPECT_LT((v.state().velocity - s.velocity).norm(), 1e-12);
  v.AdvanceTo(3.0);
  EXPECT_LT((v.state().position - Vec3(3.0, 2.0, 1.5)).norm(), 1e-12);
}

}  // namespace
}  // namespace paplan::sim
