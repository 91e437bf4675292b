// Attitude, yaw and body rates from the flat outputs (SPEC §3).
//
// The yaw ψ(t), ψ̇(t) comes from a core::YawProfile (yaw_policy.h): by default it faces the goal
// and is held inside the horizontal yaw_hold_radius around it, with exact entry and exit times.
//
// Attitude: τ = s̈ + g e_z, f = ‖τ‖ (mass-normalised thrust, m/s²), z_B = τ/f,
// x_C = (cos ψ, sin ψ, 0), y_B = z_B × x_C / ‖·‖, x_B = y_B × z_B, R_WB = [x_B y_B z_B].
// Body rates (body frame, rad/s): h = (j − (z_B·j) z_B)/f, p = −h·y_B, q = h·x_B and the exact
// r = (p z_B·x_C + ψ̇ y_B·y_C)/(x_B·x_C) with y_C = (−sin ψ, cos ψ, 0) (not Mellinger's
// approximation).
#pragma once

#include "paplan/core/trajectory.h"
#include "paplan/core/types.h"
#include "paplan/core/yaw_policy.h"

namespace paplan::core {

struct FlatState {
  Vec3 position;      // t_WB, world
  Vec3 velocity;      // world
  Vec3 acceleration;  // world
  Vec3 jerk;          // world
  double yaw = 0.0;
  double yaw_rate = 0.0;
  double thrust = 0.0;  // f, m/s²
  Mat3 R_WB;            // body → world
  Vec3 omega;           // body rates (p, q, r), body frame
};

// Attitude and body rates from acceleration, jerk, yaw and yaw rate. thrust must be > 0.
void AttitudeAndRates(const Vec3& acceleration, const Vec3& jerk, double yaw, double yaw_rate,
                      Mat3* R_WB, Vec3* omega, double* thrust);

// Only the attitude: R_WB from the acceleration and yaw (used for a state given without R_WB).
Mat3 AttitudeFromAcceleration(const Vec3& acceleration, double yaw);

FlatState EvaluateFlat(const Trajectory& traj, const YawProfile& yaw, double t);

}  // namespace paplan::core

namespace paplan::core {

// The yaw ψ of SPEC §3 whose attitude is R_WB: the inverse of AttitudeAndRates' yaw. x_C is
// horizontal and perpendicular to y_B, so ψ = atan2(−y_B.x, y_B.y) with y_B = R_WB.col(1);
// in (−π, π]. It is not the heading of the body x-axis, atan2(x_B.y, x_B.x), which differs
// from ψ as soon as the vehicle tilts other than about x_C or y_C.
double YawOfAttitude(const Mat3& R_WB);

}  // namespace paplan::core
