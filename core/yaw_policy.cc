#include "paplan/core/yaw_policy.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "paplan/core/bezier.h"
#include "paplan/core/polynomial.h"

namespace paplan::core {

namespace {

// The free yaw of `policy` at t, and its rate (yaw_policy.h); `params` are the lane parameters.
void FreeYaw(const YawPolicy& policy, const std::array<double, kYawParams>& params, const Trajectory& traj, double t,
             double* yaw, double* yaw_rate) {
  switch (policy.mode) {
    case YawMode::kFaceGoal: {
      const Vec3 d = policy.goal - traj.Position(t);
      const Vec3 v = traj.Velocity(t);
      *yaw = std::atan2(d.y(), d.x());
      const double r2 = d.x() * d.x() + d.y() * d.y();
      // ψ = atan2(d_y, d_x), ḋ = −v: ψ̇ = (d_x ḋ_y − d_y ḋ_x)/r² = (d_y v_x − d_x v_y)/r².
      *yaw_rate = r2 > 0.0 ? (d.y() * v.x() - d.x() * v.y()) / r2 : 0.0;
      return;
    }
    case YawMode::kFaceVelocity: {
      const Vec3 v = traj.Velocity(t);
      const Vec3 a = traj.Acceleration(t);
      *yaw = std::atan2(v.y(), v.x());
      const double s2 = v.x() * v.x() + v.y() * v.y();
      // ψ = atan2(v_y, v_x): ψ̇ = (v_x a_y − v_y a_x)/‖v_xy‖².
      *yaw_rate = s2 > 0.0 ? (v.x() * a.y() - v.y() * a.x()) / s2 : 0.0;
      return;
    }
    case YawMode::kAware: {
      // The quintic, held at ψ(T) past T (and at ψ(0) before 0).
      const double T = traj.duration(), s = std::clamp(t, 0.0, T);
      const Polynomial psi(params.data(), 6);
      *yaw = psi.Evaluate(s);
      *yaw_rate = (t >= T || t < 0.0) ? 0.0 : psi.Derivative().Evaluate(s);
      return;
    }
  }
  *yaw = 0.0;
  *yaw_rate = 0.0;
}

// Distance from `c` to the box of the 2-D points (X[i], Y[i]), i < n (0 inside it).
double GapToBox(const double* X, const double* Y, int n, double cx, double cy) {
  double gap2 = 0.0;
  for (const double* P : {X, Y}) {
    const double lo = *std::min_element(P, P + n), hi = *std::max_element(P, P + n);
    const double g = P == X ? cx : cy, gap = g < lo ? lo - g : (g > hi ? g - hi : 0.0);
    gap2 += gap * gap;
  }
  return std::sqrt(gap2);
}

// q(t), negative exactly where the yaw is held; false when it is held nowhere on [0, T], which a
// cheap exact exclusion often shows without the root search: the horizontal path (or its
// hodograph, the velocity) lies in the bounding box of its Bézier control points (bezier.h), so
// when that box is farther than the threshold (plus 1 µm, or 1 µm/s, for rounding) from the goal
// (from zero velocity), q > 0 throughout.
bool HoldPolynomial(const YawPolicy& policy, const Trajectory& traj, Polynomial* q) {
  const double T = traj.duration();
  switch (policy.mode) {
    case YawMode::kFaceGoal: {
      const double r = policy.hold_radius;
      if (!(r > 0.0)) return false;
      double P[2][6];
      for (int axis = 0; axis < 2; ++axis) AxisBezier(traj, axis, 0.0, T, P[axis]);
      if (GapToBox(P[0], P[1], 6, policy.goal.x(), policy.goal.y()) > r + 1e-6) return false;
      const Polynomial dx = Polynomial{policy.goal.x()} - traj.Axis(0);
      const Polynomial dy = Polynomial{policy.goal.y()} - traj.Axis(1);
      *q = dx * dx + dy * dy - Polynomial{r * r};
      return true;
    }
    case YawMode::kFaceVelocity: {
      const double vmin = policy.min_speed;
      if (!(vmin > 0.0)) return false;
      // The velocity's control points are 5 (P_{i+1} − P_i)/T.
      double P[2][6], V[2][5];
      for (int axis = 0; axis < 2; ++axis) {
        AxisBezier(traj, axis, 0.0, T, P[axis]);
        for (int i = 0; i < 5; ++i) V[axis][i] = 5.0 / T * (P[axis][i + 1] - P[axis][i]);
      }
      if (GapToBox(V[0], V[1], 5, 0.0, 0.0) > vmin + 1e-6) return false;
      const Polynomial vx = traj.Axis(0, 1), vy = traj.Axis(1, 1);
      *q = vx * vx + vy * vy - Polynomial{vmin * vmin};
      return true;
    }
    case YawMode::kAware: return false;
  }
  return false;
}

}  // namespace

const char* ToString(YawMode mode) {
  switch (mode) {
    case YawMode::kFaceGoal: return "goal";
    case YawMode::kFaceVelocity: return "velocity";
    case YawMode::kAware: return "aware";
  }
  return "unknown";
}

double MaxYawRate(const double* c, double T) {
  const Polynomial rate = Polynomial(c, 6).Derivative();
  double roots[Polynomial::kMaxDegree];
  const int n = rate.Derivative().RealRootsIn(0.0, T, roots);
  double peak = std::max(std::fabs(rate.Evaluate(0.0)), std::fabs(rate.Evaluate(T)));
  for (int i = 0; i < n; ++i) peak = std::max(peak, std::fabs(rate.Evaluate(roots[i])));
  return peak;
}

double AwareEndYaw(double current_yaw, double target) { return current_yaw + WrapAngle(target - current_yaw); }

double WrapAngle(double a) {
  if (!std::isfinite(a)) return a;
  a = std::remainder(a, 2.0 * kPi);  // [−π, π]
  return a <= -kPi ? a + 2.0 * kPi : a;
}

bool ParseYawMode(std::string_view name, YawMode* mode) {
  for (YawMode m : {YawMode::kFaceGoal, YawMode::kFaceVelocity, YawMode::kAware}) {
    if (name == ToString(m)) {
      *mode = m;
      return true;
    }
  }
  return false;
}

YawProfile::YawProfile(const Trajectory& traj, const Vec3& goal, double current_yaw, double hold_radius)
    : YawProfile(traj, FaceGoal(goal, hold_radius), current_yaw) {}

YawProfile::YawProfile(const Trajectory& traj, const YawPolicy& policy, const YawState& current, double end_yaw)
    : policy_(policy) {
  if (policy_.mode == YawMode::kAware) {
    // The minimum-jerk quintic to rest, from the position axis' own construction (x = ψ).
    aware_T_ = traj.duration();
    const double T = aware_T_;
    // The end yaw as given (the caller chose the way round: AwareEndYaw), so that a rest keeps
    // the turn being flown even where that is more than π from where the yaw is now.
    const double end = std::isfinite(end_yaw)
                           ? end_yaw
                           : current.angle + 0.5 * T * current.rate + T * T / 12.0 * current.acceleration;
    const Trajectory q = Trajectory::MinJerk(Vec3(current.angle, 0.0, 0.0), Vec3(current.rate, 0.0, 0.0),
                                             Vec3(current.acceleration, 0.0, 0.0), Vec3(end, 0.0, 0.0), T);
    for (int k = 0; k < 6; ++k) aware_[static_cast<std::size_t>(k)] = q.c(0, k);
    return;
  }
  Polynomial q;
  if (!HoldPolynomial(policy_, traj, &q)) return;
  const double T = traj.duration();
  double roots[Polynomial::kMaxDegree];
  const int n = q.RealRootsIn(0.0, T, roots);
  // Break [0, T] at the roots; each piece is wholly inside or outside.
  std::vector<double> breaks{0.0};
  for (int i = 0; i < n; ++i)
    if (roots[i] > breaks.back()) breaks.push_back(roots[i]);
  if (breaks.back() < T) breaks.push_back(T);
  for (std::size_t i = 0; i + 1 < breaks.size(); ++i) {
    const double a = breaks[i], b = breaks[i + 1];
    if (q.Evaluate(0.5 * (a + b)) >= 0.0) continue;  // not held
    double held = current.angle, rate;
    if (a != 0.0) FreeYaw(policy_, lane_params(), traj, a, &held, &rate);
    if (!holds_.empty() && holds_.back().end == a) {
      holds_.back().end = b;  // a tangency split one held run in two
    } else {
      holds_.push_back({a, b, held});
    }
  }
  // Facing the velocity, a hold that reaches T reaches past it: the sample times jT/N may round
  // an ulp past T, where a candidate is at rest and its velocity's direction is rounding noise.
  // (The goal rule keeps its closed [a, T], whose free yaw past T is well defined.)
  if (policy_.mode == YawMode::kFaceVelocity && !holds_.empty() && holds_.back().end == T)
    holds_.back().end = std::numeric_limits<double>::infinity();
}

double YawProfile::YawAcceleration(double t) const {
  if (policy_.mode != YawMode::kAware || t < 0.0 || t >= aware_T_) return 0.0;
  return Polynomial(aware_.data(), 6).Derivative().Derivative().Evaluate(t);
}

YawState YawProfile::StateAt(const Trajectory& traj, double t) const {
  YawState s;
  Evaluate(traj, t, &s.angle, &s.rate);
  s.acceleration = YawAcceleration(t);
  return s;
}

void YawProfile::Evaluate(const Trajectory& traj, double t, double* yaw, double* yaw_rate) const {
  for (const Hold& h : holds_) {
    if (t >= h.begin && t <= h.end) {
      *yaw = h.yaw;
      *yaw_rate = 0.0;
      return;
    }
  }
  FreeYaw(policy_, lane_params(), traj, t, yaw, yaw_rate);
}

std::array<double, kYawParams> YawProfile::lane_params() const {
  switch (policy_.mode) {
    case YawMode::kFaceGoal: return {policy_.goal.x(), policy_.goal.y()};
    case YawMode::kFaceVelocity: return {};
    case YawMode::kAware: return aware_;
  }
  return {};
}

}  // namespace paplan::core
