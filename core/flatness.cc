#include "paplan/core/flatness.h"

#include <algorithm>
#include <cmath>

#include "paplan/core/bezier.h"

namespace paplan::core {

namespace {

double YawToGoal(const Vec3& goal, const Vec3& p) {
  return std::atan2(goal.y() - p.y(), goal.x() - p.x());
}

}  // namespace

YawProfile::YawProfile(const Trajectory& traj, const Vec3& goal, double current_yaw,
                       double hold_radius)
    : goal_(goal) {
  const double T = traj.duration();
  if (!(hold_radius > 0.0)) return;
  // Cheap exact exclusion: the horizontal path lies in the bounding box of its Bézier control
  // points (bezier.h), so when that box is farther from the goal than the radius (plus 1 µm for
  // rounding), q(t) > 0 throughout and there is no hold; the root search would find none. Most
  // candidates far from the goal end here.
  double gap2 = 0.0;
  for (int axis = 0; axis < 2; ++axis) {
    double P[6];
    AxisBezier(traj, axis, 0.0, T, P);
    const double lo = *std::min_element(P, P + 6), hi = *std::max_element(P, P + 6);
    const double g = goal[axis], gap = g < lo ? lo - g : (g > hi ? g - hi : 0.0);
    gap2 += gap * gap;
  }
  if (std::sqrt(gap2) > hold_radius + 1e-6) return;
  // q(t) = (g_x − x)² + (g_y − y)² − r²: negative inside the hold radius.
  const Polynomial dx = Polynomial{goal.x()} - traj.Axis(0);
  const Polynomial dy = Polynomial{goal.y()} - traj.Axis(1);
  const Polynomial q = dx * dx + dy * dy - Polynomial{hold_radius * hold_radius};
  double roots[Polynomial::kMaxDegree];
  const int n = q.RealRootsIn(0.0, T, roots);
  // Break [0, T] at the roots; each piece is wholly inside or outside.
  std::vector<double> breaks{0.0};
  for (int i = 0; i < n; ++i)
    if (roots[i] > breaks.back()) breaks.push_back(roots[i]);
  if (breaks.back() < T) breaks.push_back(T);
  for (std::size_t i = 0; i + 1 < breaks.size(); ++i) {
    const double a = breaks[i], b = breaks[i + 1];
    if (q.Evaluate(0.5 * (a + b)) >= 0.0) continue;  // outside
    const double held = (a == 0.0) ? current_yaw : YawToGoal(goal, traj.Position(a));
    if (!holds_.empty() && holds_.back().end == a) {
      holds_.back().end = b;  // a tangency split one inside run in two
    } else {
      holds_.push_back({a, b, held});
    }
  }
}

void YawProfile::Evaluate(const Trajectory& traj, double t, double* yaw, double* yaw_rate) const {
  for (const Hold& h : holds_) {
    if (t >= h.begin && t <= h.end) {
      *yaw = h.yaw;
      *yaw_rate = 0.0;
      return;
    }
  }
  const Vec3 d = goal_ - traj.Position(t);
  const Vec3 v = traj.Velocity(t);
  *yaw = std::atan2(d.y(), d.x());
  const double r2 = d.x() * d.x() + d.y() * d.y();
  // ψ = atan2(d_y, d_x), ḋ = −v: ψ̇ = (d_x ḋ_y − d_y ḋ_x)/r² = (d_y v_x − d_x v_y)/r².
  *yaw_rate = r2 > 0.0 ? (d.y() * v.x() - d.x() * v.y()) / r2 : 0.0;
}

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
