#include "paplan/core/feasibility.h"

#include <algorithm>
#include <cmath>

namespace paplan::core {

namespace {

struct AxisPolys {
  Polynomial acc[3], jerk[3], snap[3];
};

// Extremes of poly over [t1, t2] given the roots of its derivative (deriv).
void Range(const Polynomial& poly, const Polynomial& deriv, double t1, double t2, double* lo,
           double* hi) {
  double a = poly.Evaluate(t1), b = poly.Evaluate(t2);
  *lo = std::min(a, b);
  *hi = std::max(a, b);
  double roots[Polynomial::kMaxDegree];
  const int n = deriv.RealRootsIn(t1, t2, roots);
  for (int i = 0; i < n; ++i) {
    const double v = poly.Evaluate(roots[i]);
    *lo = std::min(*lo, v);
    *hi = std::max(*hi, v);
  }
}

double Thrust(const Trajectory& traj, double t) {
  return (traj.Acceleration(t) + Vec3(0.0, 0.0, kGravity)).norm();
}

InputFeasibility CheckSection(const Trajectory& traj, const AxisPolys& ax,
                              const InputLimits& lim, double t1, double t2) {
  for (double t : {t1, t2}) {
    const double f = Thrust(traj, t);
    if (f < lim.f_min || f > lim.f_max) return InputFeasibility::kInfeasible;
  }
  if (t2 - t1 < lim.min_section_s) return InputFeasibility::kIndeterminable;

  double f_lo_sq = 0.0, f_hi_sq = 0.0, j_hi_sq = 0.0;
  for (int i = 0; i < 3; ++i) {
    double lo, hi;
    Range(ax.acc[i], ax.jerk[i], t1, t2, &lo, &hi);
    if (i == 2) {
      lo += kGravity;
      hi += kGravity;
    }
    if (lo * hi > 0.0) f_lo_sq += std::min(lo * lo, hi * hi);  // 0 where the axis changes sign
    f_hi_sq += std::max(lo * lo, hi * hi);
    double jlo, jhi;
    Range(ax.jerk[i], ax.snap[i], t1, t2, &jlo, &jhi);
    j_hi_sq += std::max(jlo * jlo, jhi * jhi);
  }
  const double f_lo = std::sqrt(f_lo_sq), f_hi = std::sqrt(f_hi_sq);
  // The whole section lies outside the thrust limits: infeasible without bisecting.
  if (f_hi < lim.f_min || f_lo > lim.f_max) return InputFeasibility::kInfeasible;
  if (f_lo >= lim.f_min && f_hi <= lim.f_max && std::sqrt(j_hi_sq) <= lim.w_max * f_lo)
    return InputFeasibility::kFeasible;

  const double mid = 0.5 * (t1 + t2);
  const InputFeasibility a = CheckSection(traj, ax, lim, t1, mid);
  if (a == InputFeasibility::kInfeasible) return a;
  const InputFeasibility b = CheckSection(traj, ax, lim, mid, t2);
  if (b == InputFeasibility::kInfeasible) return b;
  if (a == InputFeasibility::kIndeterminable || b == InputFeasibility::kIndeterminable)
    return InputFeasibility::kIndeterminable;
  return InputFeasibility::kFeasible;
}

}  // namespace

InputFeasibility CheckInputFeasibility(const Trajectory& traj, const InputLimits& limits) {
  AxisPolys ax;
  for (int i = 0; i < 3; ++i) {
    ax.acc[i] = traj.Axis(i, 2);
    ax.jerk[i] = ax.acc[i].Derivative();
    ax.snap[i] = ax.jerk[i].Derivative();
  }
  return CheckSection(traj, ax, limits, 0.0, traj.duration());
}

double MaxSpeed(const Trajectory& traj) {
  Polynomial va;
  for (int i = 0; i < 3; ++i) {
    const Polynomial v = traj.Axis(i, 1);
    va = va + v * v.Derivative();
  }
  const double T = traj.duration();
  double best = std::max(traj.Velocity(0.0).squaredNorm(), traj.Velocity(T).squaredNorm());
  double roots[Polynomial::kMaxDegree];
  const int n = va.RealRootsIn(0.0, T, roots);
  for (int i = 0; i < n; ++i) best = std::max(best, traj.Velocity(roots[i]).squaredNorm());
  return std::sqrt(best);
}

double MinHeight(const Trajectory& traj) {
  const double T = traj.duration();
  const Polynomial z = traj.Axis(2);
  double lo, hi;
  Range(z, z.Derivative(), 0.0, T, &lo, &hi);
  return lo;
}

double MaxTiltExcess(const Trajectory& traj, double tan2_tilt_max) {
  const Polynomial ax = traj.Axis(0, 2), ay = traj.Axis(1, 2);
  const Polynomial fz = traj.Axis(2, 2) + Polynomial({kGravity});
  const Polynomial e = ax * ax + ay * ay - fz * fz * tan2_tilt_max;
  const double T = traj.duration();
  double lo, hi;
  Range(e, e.Derivative(), 0.0, T, &lo, &hi);
  return hi;
}

bool HasTiltLimit(double tilt_max) { return tilt_max < 0.5 * kPi - 1e-12; }

bool WithinTiltLimit(const Trajectory& traj, double tilt_max) {
  if (!HasTiltLimit(tilt_max)) return true;
  if (!(traj.Acceleration(0.0).z() + kGravity > 0.0)) return false;
  const double t = std::tan(tilt_max);
  return MaxTiltExcess(traj, t * t) <= 0.0;
}

}  // namespace paplan::core
