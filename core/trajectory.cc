#include "paplan/core/trajectory.h"

#include "paplan/core/check.h"

namespace paplan::core {

Trajectory Trajectory::MinJerk(const Vec3& p0, const Vec3& v0, const Vec3& a0, const Vec3& pf,
                               double T) {
  PAPLAN_DCHECK(T > 0.0);
  Trajectory tr;
  tr.T_ = T;
  const double T2 = T * T, T3 = T2 * T, T4 = T3 * T, T5 = T4 * T;
  for (int i = 0; i < 3; ++i) {
    const double dp = pf[i] - p0[i] - v0[i] * T - 0.5 * a0[i] * T2;
    const double dv = -v0[i] - a0[i] * T;
    const double da = -a0[i];
    const double alpha = (720.0 * dp - 360.0 * T * dv + 60.0 * T2 * da) / T5;
    const double beta = (-360.0 * T * dp + 168.0 * T2 * dv - 24.0 * T3 * da) / T5;
    const double gamma = (60.0 * T2 * dp - 24.0 * T3 * dv + 3.0 * T4 * da) / T5;
    auto& c = tr.c_[static_cast<std::size_t>(i)];
    c = {p0[i], v0[i], 0.5 * a0[i], gamma / 6.0, beta / 24.0, alpha / 120.0};
  }
  return tr;
}

Vec3 Trajectory::alpha() const { return Vec3(c_[0][5], c_[1][5], c_[2][5]) * 120.0; }
Vec3 Trajectory::beta() const { return Vec3(c_[0][4], c_[1][4], c_[2][4]) * 24.0; }
Vec3 Trajectory::gamma() const { return Vec3(c_[0][3], c_[1][3], c_[2][3]) * 6.0; }

Vec3 Trajectory::Derivative(double t, int order) const {
  PAPLAN_DCHECK(order >= 0 && order < kOrder);
  Vec3 out;
  for (int i = 0; i < 3; ++i) {
    const auto& c = c_[static_cast<std::size_t>(i)];
    // Horner on the derivative: d^order/dt^order Σ c_k t^k = Σ_{k>=order} k!/(k-order)! c_k t^(k-order).
    double r = 0.0;
    for (int k = kOrder - 1; k >= order; --k) {
      double f = 1.0;
      for (int m = 0; m < order; ++m) f *= static_cast<double>(k - m);
      r = r * t + f * c[static_cast<std::size_t>(k)];
    }
    out[i] = r;
  }
  return out;
}

Polynomial Trajectory::Axis(int axis, int order) const {
  Polynomial p(c_[static_cast<std::size_t>(axis)].data(), kOrder);
  for (int i = 0; i < order; ++i) p = p.Derivative();
  return p;
}

Polynomial Trajectory::Dot(const Vec3& n, int order, double offset) const {
  return Axis(0, order) * n.x() + Axis(1, order) * n.y() + Axis(2, order) * n.z() +
         Polynomial{offset};
}

Trajectory Trajectory::Transformed(const Mat3& R, const Vec3& t0) const {
  Trajectory out;
  out.T_ = T_;
  for (int k = 0; k < kOrder; ++k) {
    Vec3 ck(c_[0][static_cast<std::size_t>(k)], c_[1][static_cast<std::size_t>(k)],
            c_[2][static_cast<std::size_t>(k)]);
    if (k == 0) ck -= t0;
    const Vec3 r = R * ck;
    for (int i = 0; i < 3; ++i) out.c_[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)] = r[i];
  }
  return out;
}

Trajectory Trajectory::Remainder(double t0) const {
  // Taylor-shift each axis: s(t0 + τ) = Σ_k s⁽ᵏ⁾(t0)/k! τ^k, exact for a quintic.
  Trajectory out;
  out.T_ = T_ - t0;
  double fact = 1.0;
  for (int k = 0; k < kOrder; ++k) {
    if (k > 0) fact *= k;
    const Vec3 d = Derivative(t0, k) / fact;
    for (int i = 0; i < 3; ++i) out.c_[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)] = d[i];
  }
  return out;
}

}  // namespace paplan::core
