// Bernstein (Bézier) form of polynomials on an interval: convex-hull bounds and a robust real-root
// isolator, for the exact collision check (SPEC §5). Header-only: it sits on the check's hot path.
//
// On [a, b], with τ = (t − a)/(b − a) ∈ [0, 1], a polynomial of degree n ≤ 5 equals
// Σ_i B_i C(n,i) τ^i (1 − τ)^(n−i). Two facts make the Bernstein coefficients B_i useful:
//   - hull: min B_i ≤ p(t) ≤ max B_i on [a, b] (a quintic trajectory axis lies in the convex
//     hull of its control points);
//   - Descartes' rule for the Bernstein basis: the number of roots in (a, b) is at most the
//     number of sign changes V of B_0..B_n, and has its parity. V = 0: no root; V = 1: exactly
//     one, bracketed by p(a) = B_0 and p(b) = B_n.
// BernsteinRoots subdivides (de Casteljau at τ = ½) until every piece has V ≤ 1, then refines
// each bracketed root by safeguarded Newton. Coefficients within rounding (1e-12 of the
// largest) of zero are ignored, so a root of even multiplicity at an end (a min-jerk Ż has one
// at T) costs nothing; a piece still ambiguous at 2⁻⁴⁰ of the interval (clustered roots) is
// reported as a root at its middle, which is conservative for every use here. The float64
// reference for these roots is Polynomial::RealRootsIn (polynomial.h); the tests compare both
// with dense sampling.
#pragma once

#include <algorithm>
#include <cmath>

#include "paplan/core/trajectory.h"

namespace paplan::core {

// Control points P[0..5] of one axis (0 = x, 1 = y, 2 = z) of traj on [a, b]: Taylor-shift the
// power basis to a, scale by h = b − a, then P_i = Σ_{j≤i} C(i,j)/C(5,j) e_j.
inline void AxisBezier(const Trajectory& traj, int axis, double a, double b, double* P) {
  double c[6];
  for (int k = 0; k < 6; ++k) c[k] = traj.c(axis, k);
  if (a != 0.0) {
    for (int j = 0; j < 5; ++j)
      for (int k = 4; k >= j; --k) c[k] += a * c[k + 1];
  }
  const double h = b - a, h2 = h * h;
  const double e0 = c[0], e1 = c[1] * h, e2 = c[2] * h2, e3 = c[3] * h2 * h;
  const double e4 = c[4] * h2 * h2, e5 = c[5] * h2 * h2 * h;
  P[0] = e0;
  P[1] = e0 + 0.2 * e1;
  P[2] = e0 + 0.4 * e1 + 0.1 * e2;
  P[3] = e0 + 0.6 * e1 + 0.3 * e2 + 0.1 * e3;
  P[4] = e0 + 0.8 * e1 + 0.6 * e2 + 0.4 * e3 + 0.2 * e4;
  P[5] = e0 + e1 + e2 + e3 + e4 + e5;
}

// Bernstein coefficients on [a, b] of the power-basis polynomial Σ_{k≤n} c_k t^k, n ≤ 5.
inline void ToBernstein(const double* coeffs, int n, double a, double b, double* B) {
  double c[6];
  for (int k = 0; k <= n; ++k) c[k] = coeffs[k];
  if (a != 0.0) {
    for (int j = 0; j < n; ++j)
      for (int k = n - 1; k >= j; --k) c[k] += a * c[k + 1];
  }
  const double h = b - a;
  double hk = 1.0;
  for (int k = 0; k <= n; ++k, hk *= h) c[k] *= hk;
  // b_i = Σ_{j≤i} C(i,j)/C(n,j) e_j.
  static constexpr double kBinom[6][6] = {{1, 0, 0, 0, 0, 0},  {1, 1, 0, 0, 0, 0},   {1, 2, 1, 0, 0, 0},
                                          {1, 3, 3, 1, 0, 0},  {1, 4, 6, 4, 1, 0},   {1, 5, 10, 10, 5, 1}};
  for (int i = 0; i <= n; ++i) {
    double s = 0.0;
    for (int j = 0; j <= i; ++j) s += kBinom[i][j] / kBinom[n][j] * c[j];
    B[i] = s;
  }
}

namespace bernstein_detail {

// Splits the coefficients on [0, 1] at τ into those on [0, τ] (left) and [τ, 1] (right).
inline void Split(const double* B, int n, double tau, double* left, double* right) {
  if (n < 0 || n > 5) return;  // degree ≤ 5 (also tells the compiler the bounds)
  double w[6];
  for (int i = 0; i <= n; ++i) w[i] = B[i];
  left[0] = w[0];
  right[n] = w[n];
  for (int r = 1; r <= n; ++r) {
    for (int i = 0; i + r <= n; ++i) w[i] = w[i] + tau * (w[i + 1] - w[i]);
    left[r] = w[0];
    right[n - r] = w[n - r];
  }
}

// p(τ) and p'(τ) (per unit τ) by de Casteljau.
inline void Evaluate(const double* B, int n, double tau, double* p, double* dp) {
  if (n < 1 || n > 5) {
    *p = n == 0 ? B[0] : 0.0;
    *dp = 0.0;
    return;
  }
  double w[6];
  for (int i = 0; i <= n; ++i) w[i] = B[i];
  for (int r = 1; r < n; ++r)
    for (int i = 0; i + r <= n; ++i) w[i] = w[i] + tau * (w[i + 1] - w[i]);
  *dp = n * (w[1] - w[0]);
  *p = w[0] + tau * (w[1] - w[0]);
}

// Sign changes of B_0..B_n, ignoring coefficients within tol of zero (Descartes counts nonzero
// coefficients; a root at an end of the piece is not in its interior).
inline int SignChanges(const double* B, int n, double tol) {
  int v = 0, last = 0;
  for (int i = 0; i <= n; ++i) {
    const int sign = B[i] > tol ? 1 : (B[i] < -tol ? -1 : 0);
    if (sign == 0) continue;
    if (last != 0 && sign != last) ++v;
    last = sign;
  }
  return v;
}

// The root of a piece with one sign change and B_0 B_n < 0, as a τ in [0, 1]: Newton from the
// secant point, kept inside the shrinking bracket, to 1e-10 of the piece (far below a
// pixel: the check only needs crossings to land inside the next pyramid's 1-pixel buffer).
inline double Refine(const double* B, int n) {
  double lo = 0.0, hi = 1.0;
  const bool neg_lo = B[0] < 0.0;
  double t = B[0] / (B[0] - B[n]);
  for (int it = 0; it < 100; ++it) {
    double p, dp;
    Evaluate(B, n, t, &p, &dp);
    if (p == 0.0) return t;
    if ((p < 0.0) == neg_lo) lo = t;
    else hi = t;
    double next = dp != 0.0 ? t - p / dp : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (std::fabs(next - t) <= 1e-10 || hi - lo <= 1e-10) return next;
    t = next;
  }
  return t;
}

// Roots of the piece [a, b], appended to out: ascending, or from b downwards when from_right;
// with first_only, only the first one found (the nearest to that end). tol is the zero level of
// the whole polynomial (rounding of its coefficients), not of this piece.
inline void Isolate(const double* B, int n, double a, double b, double tol, int depth, bool from_right,
                    bool first_only, double* out, int* count, int cap) {
  if (*count >= cap) return;
  const int v = SignChanges(B, n, tol);
  if (v == 0) return;
  if (v == 1 && std::fabs(B[0]) > tol && std::fabs(B[n]) > tol) {
    out[(*count)++] = a + (b - a) * Refine(B, n);
    return;
  }
  if (depth >= 40) {
    out[(*count)++] = 0.5 * (a + b);
    return;
  }
  double L[6], R[6];
  Split(B, n, 0.5, L, R);
  const double m = 0.5 * (a + b);
  if (from_right) {
    Isolate(R, n, m, b, tol, depth + 1, from_right, first_only, out, count, cap);
    if (first_only && *count > 0) return;
    Isolate(L, n, a, m, tol, depth + 1, from_right, first_only, out, count, cap);
  } else {
    Isolate(L, n, a, m, tol, depth + 1, from_right, first_only, out, count, cap);
    if (first_only && *count > 0) return;
    Isolate(R, n, m, b, tol, depth + 1, from_right, first_only, out, count, cap);
  }
}

// The zero level of a polynomial given by Bernstein coefficients: a few ulps of the largest.
inline double ZeroLevel(const double* B, int n) {
  double m = 0.0;
  for (int i = 0; i <= n; ++i) m = std::max(m, std::fabs(B[i]));
  return 1e-12 * m;
}

}  // namespace bernstein_detail

// The real roots in (a, b) of the polynomial with Bernstein coefficients B (degree n ≤ 5) on
// [a, b] where it changes sign, ascending; at most cap. Values within 1e-12 of the largest
// coefficient count as zero, so a root at an end, or a touching (even) root, is not reported:
// every use here needs only the sign changes.
inline int BernsteinRoots(const double* B, int n, double a, double b, double* out, int cap = 5) {
  int count = 0;
  bernstein_detail::Isolate(B, n, a, b, bernstein_detail::ZeroLevel(B, n), 0, false, false, out, &count, cap);
  return count;
}

// The sign change nearest to b (from_b) or to a; false if there is none in (a, b).
inline bool BernsteinNearestRoot(const double* B, int n, double a, double b, bool from_b, double* root) {
  int count = 0;
  bernstein_detail::Isolate(B, n, a, b, bernstein_detail::ZeroLevel(B, n), 0, from_b, true, root, &count, 1);
  return count > 0;
}

// An upper bound on the speed ‖ṡ(t)‖ over [0, T]: the largest norm of the velocity's control
// points 5 (P_{i+1} − P_i)/T (the norm is convex, so the hull bound holds).
inline double SpeedBound(const Trajectory& traj) {
  const double T = traj.duration();
  double P[3][6];
  for (int axis = 0; axis < 3; ++axis) AxisBezier(traj, axis, 0.0, T, P[axis]);
  double v2 = 0.0;
  for (int i = 0; i < 5; ++i) {
    double s = 0.0;
    for (int axis = 0; axis < 3; ++axis) {
      const double d = P[axis][i + 1] - P[axis][i];
      s += d * d;
    }
    v2 = std::max(v2, s);
  }
  return 5.0 / T * std::sqrt(v2);
}

}  // namespace paplan::core
