#include "paplan/core/polynomial.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "paplan/core/check.h"

namespace paplan::core {

Polynomial::Polynomial(const double* coeffs, int count) {
  PAPLAN_DCHECK(count >= 0 && count <= kMaxDegree + 1);
  for (int i = 0; i < count; ++i) c_[static_cast<std::size_t>(i)] = coeffs[i];
  degree_ = std::max(0, count - 1);
  Trim();
}

Polynomial::Polynomial(std::initializer_list<double> coeffs)
    : Polynomial(coeffs.begin(), static_cast<int>(coeffs.size())) {}

void Polynomial::Trim() {
  while (degree_ > 0 && c_[static_cast<std::size_t>(degree_)] == 0.0) --degree_;
}

double Polynomial::Evaluate(double t) const {
  double r = c_[static_cast<std::size_t>(degree_)];
  for (int i = degree_ - 1; i >= 0; --i) r = r * t + c_[static_cast<std::size_t>(i)];
  return r;
}

Polynomial Polynomial::Derivative() const {
  Polynomial d;
  for (int i = 1; i <= degree_; ++i) d.c_[static_cast<std::size_t>(i - 1)] = i * c_[static_cast<std::size_t>(i)];
  d.degree_ = std::max(0, degree_ - 1);
  d.Trim();
  return d;
}

Polynomial Polynomial::operator+(const Polynomial& o) const {
  Polynomial r;
  r.degree_ = std::max(degree_, o.degree_);
  for (int i = 0; i <= r.degree_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    r.c_[k] = c_[k] + o.c_[k];
  }
  r.Trim();
  return r;
}

Polynomial Polynomial::operator-(const Polynomial& o) const { return *this + o * -1.0; }

Polynomial Polynomial::operator*(double s) const {
  Polynomial r = *this;
  for (int i = 0; i <= degree_; ++i) r.c_[static_cast<std::size_t>(i)] *= s;
  r.Trim();
  return r;
}

Polynomial Polynomial::operator*(const Polynomial& o) const {
  PAPLAN_DCHECK(degree_ + o.degree_ <= kMaxDegree);
  Polynomial r;
  r.degree_ = degree_ + o.degree_;
  for (int i = 0; i <= degree_; ++i)
    for (int j = 0; j <= o.degree_; ++j)
      r.c_[static_cast<std::size_t>(i + j)] += c_[static_cast<std::size_t>(i)] * o.c_[static_cast<std::size_t>(j)];
  r.Trim();
  return r;
}

namespace {

// A bound on the rounding error of Horner's rule for p at t: 2 (n + 1) eps Σ |c_i| |t|^i.
// |p(t)| below it is indistinguishable from zero.
double ZeroTolerance(const Polynomial& p, double t) {
  const double m = std::fabs(t);
  double s = 0.0, mi = 1.0;
  for (int i = 0; i <= p.degree(); ++i, mi *= m) s += std::fabs(p[i]) * mi;
  return 2.0 * (p.degree() + 1) * std::numeric_limits<double>::epsilon() * s;
}

// The single root of a monotonic p on [lo, hi], given a sign change. Newton steps are taken
// only while they stay inside the bracket; otherwise the bracket is bisected.
double SolveBracketed(const Polynomial& p, const Polynomial& dp, double lo, double hi,
                      double flo) {
  double t = 0.5 * (lo + hi);
  for (int it = 0; it < 200; ++it) {
    const double f = p.Evaluate(t);
    if (f == 0.0) return t;
    if ((f < 0.0) == (flo < 0.0)) {
      lo = t;
      flo = f;
    } else {
      hi = t;
    }
    const double d = dp.Evaluate(t);
    double next = (d != 0.0) ? t - f / d : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (hi - lo <= 4.0 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::fabs(t)) ||
        next == t)
      return next;
    t = next;
  }
  return t;
}

}  // namespace

int Polynomial::RealRootsIn(double a, double b, double* out) const {
  if (!(a <= b)) return 0;
  if (degree_ == 0) return 0;  // constant: either no roots or identically zero
  if (degree_ == 1) {
    const double r = -c_[0] / c_[1];
    if (r >= a && r <= b) {
      out[0] = r;
      return 1;
    }
    return 0;
  }
  // Break points: a, the roots of p' inside (a, b), b.
  const Polynomial dp = Derivative();
  double crit[kMaxDegree + 2];
  int nc = dp.RealRootsIn(a, b, crit + 1);
  crit[0] = a;
  crit[nc + 1] = b;
  const int nb = nc + 2;

  int n = 0;
  auto push = [&](double r) {
    if (n > 0 && std::fabs(r - out[n - 1]) <= 1e-12 * std::max(1.0, std::fabs(r))) return;
    if (n < kMaxDegree) out[n++] = r;
  };
  double f_prev = Evaluate(crit[0]);
  if (std::fabs(f_prev) <= ZeroTolerance(*this, crit[0])) push(crit[0]);
  for (int i = 1; i < nb; ++i) {
    const double lo = crit[i - 1], hi = crit[i];
    const double f_hi = Evaluate(hi);
    const bool lo_zero = std::fabs(f_prev) <= ZeroTolerance(*this, lo);
    const bool hi_zero = std::fabs(f_hi) <= ZeroTolerance(*this, hi);
    if (!lo_zero && !hi_zero && ((f_prev < 0.0) != (f_hi < 0.0)) && hi > lo) {
      push(SolveBracketed(*this, dp, lo, hi, f_prev));
    }
    if (hi_zero) push(hi);
    f_prev = f_hi;
  }
  return n;
}

}  // namespace paplan::core
