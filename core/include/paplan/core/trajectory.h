// Minimum-jerk trajectories that end at rest (SPEC §2; Mueller, Hehn, D'Andrea, T-RO 2015).
//
// Per axis, s(t) = α/120 t⁵ + β/24 t⁴ + γ/6 t³ + a0/2 t² + v0 t + p0 for t in [0, T], with
// s(T) = pf and ṡ(T) = s̈(T) = 0. The axes are independent.
//
// Storage: the ascending power-basis coefficients c[k] (k = 0..5) of each axis, so that
// s(t) = Σ c[k] t^k; c[0] = p0, c[1] = v0, c[2] = a0/2, c[3] = γ/6, c[4] = β/24, c[5] = α/120.
// Frames: whatever frame p0, v0, a0, pf are given in (the world frame unless stated);
// Transformed() maps the polynomial rigidly into another frame, which keeps it quintic.
#pragma once

#include <array>

#include "paplan/core/polynomial.h"
#include "paplan/core/types.h"

namespace paplan::core {

class Trajectory {
 public:
  static constexpr int kOrder = 6;  // coefficients per axis

  Trajectory() = default;

  // The minimum-jerk trajectory from (p0, v0, a0) to rest at pf after T > 0 seconds.
  static Trajectory MinJerk(const Vec3& p0, const Vec3& v0, const Vec3& a0, const Vec3& pf,
                            double T);

  double duration() const { return T_; }
  // c(axis, k): coefficient of t^k on axis (0 = x, 1 = y, 2 = z).
  double c(int axis, int k) const { return c_[static_cast<std::size_t>(axis)][static_cast<std::size_t>(k)]; }
  // Mueller's α, β, γ for each axis.
  Vec3 alpha() const;
  Vec3 beta() const;
  Vec3 gamma() const;

  Vec3 Position(double t) const { return Derivative(t, 0); }
  Vec3 Velocity(double t) const { return Derivative(t, 1); }
  Vec3 Acceleration(double t) const { return Derivative(t, 2); }
  Vec3 Jerk(double t) const { return Derivative(t, 3); }
  Vec3 Snap(double t) const { return Derivative(t, 4); }
  // The order-th time derivative, 0..5.
  Vec3 Derivative(double t, int order) const;

  // One axis as a Polynomial in t (the order-th derivative).
  Polynomial Axis(int axis, int order = 0) const;
  // n · s⁽ᵒʳᵈᵉʳ⁾(t) + offset as a polynomial in t.
  Polynomial Dot(const Vec3& n, int order = 0, double offset = 0.0) const;

  // p'(t) = R (s(t) - t0): the same motion expressed in another frame.
  Trajectory Transformed(const Mat3& R, const Vec3& t0) const;

  // The rest of this trajectory from time t0 on, re-timed to start at 0 (duration T - t0).
  Trajectory Remainder(double t0) const;

 private:
  std::array<std::array<double, kOrder>, 3> c_{};
  double T_ = 0.0;
};

}  // namespace paplan::core
