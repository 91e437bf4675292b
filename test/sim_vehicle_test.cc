// Tests of tools/sim/vehicle.cc: perfect tracking, the estimate-to-truth mapping, the lag and
// the incumbent.
#include "sim/vehicle.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace paplan::sim {
namespace {

using core::Mat3;
using core::Trajectory;
using core::Vec3;

const Vec3 kGoal(10.0, 2.0, 1.5);

Mat3 RotZ(double a) { return Eigen::AngleAxisd(a, Vec3::UnitZ()).toRotationMatrix(); }

double TiltDeg(const Mat3& R_WB) { return std::acos(std::clamp(R_WB(2, 2), -1.0, 1.0)) * 180.0 / M_PI; }

// An aggressive first plan: 5.7 m diagonal to the goal's direction in 1.45 s, which tilts the
// vehicle up to 60° (the heading of x_B and the flatness yaw ψ differ most there).
const Vec3 kStart(0.0, 0.0, 1.5);
Trajectory Aggressive() { return Trajectory::MinJerk(kStart, Vec3::Zero(), Vec3::Zero(), Vec3(4.0, 4.0, 2.0), 1.45); }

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
  v.Follow(traj, kGoal, 0.3, RotZ(0.2));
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
  v.Follow(traj, kGoal, 0.3, RotZ(yaw_est));
  v.AdvanceTo(2.0);
  const Vec3 moved = v.state().position - start;
  EXPECT_LT((moved - 2.0 * Vec3(std::cos(0.1), std::sin(0.1), 0.0)).norm(), 1e-12) << moved.transpose();
  // The yaw is the planned one plus the same offset.
  const core::YawProfile yaw(traj, kGoal, yaw_est);
  double planned, rate;
  yaw.Evaluate(traj, 1.0, &planned, &rate);
  Vehicle w(VehicleOptions(), start, 0.0);
  w.Follow(traj, kGoal, 0.3, RotZ(yaw_est));
  w.AdvanceTo(1.0);
  EXPECT_NEAR(w.state().yaw, planned + 0.1, 1e-12);
}

TEST(SimVehicle, AFirstOrderLagTrailsTheReferenceWithConsistentDerivatives) {
  VehicleOptions lagged;
  lagged.lag_s = 0.2;
  const Vec3 start(0.0, 0.0, 1.5);
  const Trajectory traj = Trajectory::MinJerk(start, Vec3::Zero(), Vec3::Zero(), Vec3(4.0, 0.0, 1.5), 3.0);
  Vehicle v(lagged, start, 0.0), ideal(VehicleOptions(), start, 0.0);
  v.Follow(traj, kGoal, 0.3, Mat3::Identity());
  ideal.Follow(traj, kGoal, 0.3, Mat3::Identity());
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

TEST(SimVehicle, ANewPlanContinuesFromTheCurrentReference) {
  const Vec3 start(0.0, 0.0, 1.5);
  Vehicle v(VehicleOptions(), start, 0.0);
  v.Follow(Trajectory::MinJerk(start, Vec3::Zero(), Vec3::Zero(), Vec3(3.0, 0.0, 1.5), 3.0), kGoal, 0.3,
           Mat3::Identity());
  v.AdvanceTo(1.0);
  const core::FlatState s = v.state();
  v.Follow(Trajectory::MinJerk(s.position, s.velocity, s.acceleration, Vec3(3.0, 2.0, 1.5), 2.0), kGoal, 0.3,
           s.R_WB);
  EXPECT_LT((v.state().position - s.position).norm(), 1e-12);
  EXPECT_LT((v.state().velocity - s.velocity).norm(), 1e-12);
  v.AdvanceTo(3.0);
  EXPECT_LT((v.state().position - Vec3(3.0, 2.0, 1.5)).norm(), 1e-12);
}

// With a perfect estimate (the true state and attitude) the vehicle flies a plan exactly where
// it was planned, at every tilt: the yaw offset between the estimate and the truth is zero
// because both are the same ψ (core::YawOfAttitude). Measured with the heading of x_B in place
// of ψ on one side, the plan was flown rotated by up to 0.17 rad at 36–38° of tilt.
TEST(SimVehicle, AtTiltsUpTo60DegreesAPerfectEstimateFliesThePlanWhereItWasPlanned) {
  double largest_tilt = 0.0;
  for (double t1 : {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0}) {
    Vehicle v(VehicleOptions(), kStart, 0.0);
    v.Follow(Aggressive(), kGoal, 0.3, RotZ(0.0));
    v.AdvanceTo(t1);
    const core::FlatState s = v.state();
    const double tilt = TiltDeg(s.R_WB);
    ASSERT_LE(tilt, 60.0) << t1;
    largest_tilt = std::max(largest_tilt, tilt);
    // The new plan turns away from the old one; the estimate is the truth.
    const Trajectory plan = Trajectory::MinJerk(s.position, s.velocity, s.acceleration,
                                                s.position + Vec3(-1.0, 3.0, 0.5), 2.0);
    v.Follow(plan, kGoal, 0.3, s.R_WB);
    for (int i = 1; i <= 40; ++i) {
      const double tau = 0.05 * i;
      v.AdvanceTo(t1 + tau);
      EXPECT_LT((v.state().position - plan.Position(tau)).norm(), 1e-3) << "replanned at " << t1 << " s, tilt "
                                                                       << tilt << "°, τ " << tau;
    }
  }
  EXPECT_GT(largest_tilt, 50.0) << "the flight must tilt far";
}

// An estimate whose attitude (and frame) is off by a known yaw rotation δ: the vehicle flies the
// planned displacement rotated by exactly δ, from where it truly is, at any tilt; and the
// incumbent it reports is the rest of that flight seen in the estimate's frame again.
TEST(SimVehicle, AnEstimateOffByAYawRotationFliesThePlanRotatedByExactlyThat) {
  const double delta = 0.2;  // ψ_true − ψ_est
  const Mat3 R_true_to_est = RotZ(-delta);
  for (double t1 : {0.2, 0.4, 0.6, 1.0}) {
    Vehicle v(VehicleOptions(), kStart, 0.0);
    v.Follow(Aggressive(), kGoal, 0.3, RotZ(0.0));
    v.AdvanceTo(t1);
    const core::FlatState s = v.state();
    const double tilt = TiltDeg(s.R_WB);
    // The VIO's frame: rotated by −δ about z and shifted.
    const Vec3 p_est = R_true_to_est * s.position + Vec3(0.3, -0.2, 0.05);
    const Vec3 v_est = R_true_to_est * s.velocity, a_est = R_true_to_est * s.acceleration;
    const Mat3 R_est = R_true_to_est * s.R_WB;
    const Trajectory plan = Trajectory::MinJerk(p_est, v_est, a_est, p_est + Vec3(-1.0, 3.0, 0.5), 2.0);
    v.Follow(plan, kGoal, 0.3, R_est);
    for (int i = 1; i <= 40; ++i) {
      const double tau = 0.05 * i;
      v.AdvanceTo(t1 + tau);
      const Vec3 want = s.position + RotZ(delta) * (plan.Position(tau) - p_est);
      EXPECT_LT((v.state().position - want).norm(), 1e-3) << "tilt " << tilt << "°, τ " << tau;
    }
  }
}

// --- the rigid body ------------------------------------------------------------------------

VehicleOptions RigidBody() {
  VehicleOptions o;
  o.rigid_body = true;
  return o;
}

TEST(SimVehicle, TheRigidBodyHoversInPlaceWithoutAPlan) {
  Vehicle v(RigidBody(), Vec3(1.0, 2.0, 1.2), 0.7);
  v.AdvanceTo(5.0);
  EXPECT_LT((v.state().position - Vec3(1.0, 2.0, 1.2)).norm(), 1e-9);
  EXPECT_NEAR(v.state().yaw, 0.7, 1e-9);
  EXPECT_NEAR(v.state().thrust, core::kGravity, 1e-9);
}

// A feasible min-jerk flight (3.3 m in 2.5 s, peak 2.6 m/s² and 2.5 m/s): the geometric
// controller with 30 ms motor lag, integrated at 1 kHz, stays within 2 cm of it (7.5 mm
// measured) and settles within 1 mm, inside SPEC §10's thrust and body-rate limits; its attitude
// is the reference's within 5° (3.6° measured: the reference's body rates start with a step,
// min-jerk from rest, and the rotors need their 30 ms to follow).
TEST(SimVehicle, TheRigidBodyTracksAFeasibleMinJerkTrajectory) {
  const Vec3 start(0.0, 0.0, 1.5), end(3.0, 1.0, 0.5);
  const Trajectory traj = Trajectory::MinJerk(start, Vec3::Zero(), Vec3::Zero(), end, 2.5);
  // Facing the goal from the start, so that the yaw reference (SPEC §3: face the goal) has no step.
  const double yaw0 = std::atan2(kGoal.y() - start.y(), kGoal.x() - start.x());
  Vehicle rigid(RigidBody(), start, yaw0), perfect(VehicleOptions(), start, yaw0);
  rigid.Follow(traj, kGoal, 0.3, RotZ(yaw0));
  perfect.Follow(traj, kGoal, 0.3, RotZ(yaw0));
  double worst = 0.0, worst_tilt = 0.0, max_rate = 0.0, min_f = 1e9, max_f = 0.0;
  for (int i = 1; i <= 450; ++i) {  // 4.5 s in 10 ms
    const double t = 0.01 * i;
    rigid.AdvanceTo(t);
    perfect.AdvanceTo(t);
    const core::FlatState &s = rigid.state(), &r = perfect.state();
    worst = std::max(worst, (s.position - r.position).norm());
    const Eigen::AngleAxisd d(r.R_WB.transpose() * s.R_WB);
    worst_tilt = std::max(worst_tilt, std::abs(d.angle()) * 180.0 / M_PI);
    max_rate = std::max(max_rate, s.omega.norm());
    min_f = std::min(min_f, s.thrust);
    max_f = std::max(max_f, s.thrust);
  }
  std::printf("rigid body against the plan: max position error %.4f m, attitude %.2f deg, |w| <= %.2f rad/s, "
              "thrust %.2f..%.2f m/s^2, final error %.5f m\n",
              worst, worst_tilt, max_rate, min_f, max_f, (rigid.state().position - end).norm());
  EXPECT_LT(worst, 0.02);
  EXPECT_LT(worst_tilt, 5.0);
  EXPECT_LT((rigid.state().position - end).norm(), 0.001);
  EXPECT_LT(rigid.state().velocity.norm(), 0.01);
  EXPECT_LE(max_rate, 20.0);
  EXPECT_GE(min_f, 5.0);
  EXPECT_LE(max_f, 30.0);
}

// The state the sensors see is the body's own: its velocity is the derivative of its position
// and its attitude's derivative is R Ω̂ (finite differences over 1 ms against the state).
TEST(SimVehicle, TheRigidBodysStateIsConsistentWithItsOwnMotion) {
  Vehicle v(RigidBody(), kStart, 0.0);
  v.Follow(Aggressive(), kGoal, 0.3, Mat3::Identity());
  v.AdvanceTo(0.7);
  const core::FlatState a = v.state();
  v.AdvanceTo(0.701);
  const core::FlatState b = v.state();
  EXPECT_LT(((b.position - a.position) / 0.001 - 0.5 * (a.velocity + b.velocity)).norm(), 1e-2);
  const Mat3 dR = (b.R_WB - a.R_WB) / 0.001;
  EXPECT_LT((dR - a.R_WB * core::Skew(0.5 * (a.omega + b.omega))).norm(), 0.05 * (1.0 + a.omega.norm()));
  EXPECT_NEAR(b.yaw, core::YawOfAttitude(b.R_WB), 1e-12);
  EXPECT_GT(TiltDeg(a.R_WB), 5.0) << "it tilts to accelerate";
}

TEST(SimVehicle, RigidBodyOptionsAreValidated) {
  VehicleOptions o = RigidBody();
  EXPECT_TRUE(o.Validate().ok());
  o.rigid.step_s = 0.01;  // 100 Hz: below the 200 Hz the model needs
  EXPECT_NE(o.Validate().message().find("step_s"), std::string::npos);
  o = RigidBody();
  o.rigid.thrust_max_m_s2 = 9.0;  // cannot hover
  EXPECT_NE(o.Validate().message().find("thrust"), std::string::npos);
}

// With the velocity rule (core/yaw_policy.h) the flown yaw is the planned one: held at the
// current yaw while the plan is slower than the rule's minimum speed, then the direction of
// travel, plus the VIO's yaw offset, as with the goal rule.
TEST(SimVehicle, FliesTheVelocityYawRuleItIsGiven) {
  Vehicle v(VehicleOptions(), kStart, 0.0);
  const double yaw_est = -0.1;  // true yaw 0: the flown yaw is the planned one + 0.1 rad
  // Diagonally backwards, 2 rad away from the goal's direction (about +x).
  const Trajectory traj = Trajectory::MinJerk(kStart, Vec3::Zero(), Vec3::Zero(), kStart + Vec3(-2.0, 3.0, 0.0), 3.0);
  core::YawPolicy policy = core::FaceGoal(kGoal);
  policy.mode = core::YawMode::kFaceVelocity;
  v.Follow(traj, policy, RotZ(yaw_est));
  const core::YawProfile planned(traj, policy, yaw_est);
  int moving = 0;
  for (double t = 0.05; t < 3.0; t += 0.05) {
    v.AdvanceTo(t);
    double yaw = 0.0, rate = 0.0;
    planned.Evaluate(traj, t, &yaw, &rate);
    EXPECT_NEAR(std::remainder(v.state().yaw - (yaw + 0.1), 2 * M_PI), 0.0, 1e-12) << t;
    const Vec3& vel = v.state().velocity;
    if (vel.head<2>().norm() < core::kDefaultYawMinSpeed + 0.05) {
      if (t < 1.5) {
        EXPECT_NEAR(std::remainder(v.state().yaw, 2 * M_PI), 0.0, 1e-12) << "held at the start's yaw, t " << t;
      }
      continue;
    }
    ++moving;
    // The flown velocity is the plan's rotated by the same 0.1 rad: the heading follows it.
    EXPECT_NEAR(std::remainder(v.state().yaw - std::atan2(vel.y(), vel.x()), 2 * M_PI), 0.0, 1e-9) << t;
    EXPECT_GT(std::abs(std::remainder(v.state().yaw - std::atan2(kGoal.y() - v.state().position.y(),
                                                                 kGoal.x() - v.state().position.x()), 2 * M_PI)),
              0.5)
        << "not the goal rule, t " << t;
  }
  EXPECT_GT(moving, 40);
}

}  // namespace
}  // namespace paplan::sim
