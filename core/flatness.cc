#include "paplan/core/flatness.h"

#include <cmath>

namespace paplan::core {

Mat3 AttitudeFromAcceleration(const Vec3& acceleration, double yaw) {
  Mat3 R;
  Vec3 omega;
  double f;
  AttitudeAndRates(acceleration, Vec3::Zero(), yaw, 0.0, &R, &omega, &f);
  return R;
}

void AttitudeAndRates(const Vec3& acceleration, const Vec3& jerk, double yaw, double yaw_rate,
                      Mat3* R_WB, Vec3* omega, double* thrust) {
  const Vec3 tau = acceleration + Vec3(0.0, 0.0, kGravity);
  const double f = tau.norm();
  const Vec3 z_b = tau / f;
  const double cy = std::cos(yaw), sy = std::sin(yaw);
  const Vec3 x_c(cy, sy, 0.0);
  const Vec3 y_c(-sy, cy, 0.0);
  const Vec3 y_b = z_b.cross(x_c).normalized();
  const Vec3 x_b = y_b.cross(z_b);
  R_WB->col(0) = x_b;
  R_WB->col(1) = y_b;
  R_WB->col(2) = z_b;
  const Vec3 h = (jerk - z_b.dot(jerk) * z_b) / f;
  const double p = -h.dot(y_b);
  const double q = h.dot(x_b);
  const double r = (p * z_b.dot(x_c) + yaw_rate * y_b.dot(y_c)) / x_b.dot(x_c);
  *omega = Vec3(p, q, r);
  *thrust = f;
}

FlatState EvaluateFlat(const Trajectory& traj, const YawProfile& yaw, double t) {
  FlatState s;
  s.position = traj.Position(t);
  s.velocity = traj.Velocity(t);
  s.acceleration = traj.Acceleration(t);
  s.jerk = traj.Jerk(t);
  yaw.Evaluate(traj, t, &s.yaw, &s.yaw_rate);
  AttitudeAndRates(s.acceleration, s.jerk, s.yaw, s.yaw_rate, &s.R_WB, &s.omega, &s.thrust);
  return s;
}

}  // namespace paplan::core

namespace paplan::core {

double YawOfAttitude(const Mat3& R_WB) { return std::atan2(-R_WB(0, 1), R_WB(1, 1)); }

}  // namespace paplan::core
