// Dense univariate polynomials of small degree, and a robust real-root finder.
//
// Coefficient order is ascending: c[0] + c[1] t + ... + c[degree] t^degree.
// The root finder is used by the exact feasibility checks (SPEC §4) and by the exact
// trajectory-in-pyramid test (SPEC §5). It isolates roots recursively: the real roots of p'
// split [a, b] into pieces on which p is monotonic, so each piece holds at most one root, found
// by safeguarded Newton/bisection to near machine precision. A root of even multiplicity (a
// touching zero) is reported when |p| at the critical point is within rounding of zero.
#pragma once

#include <array>
#include <cstddef>

namespace paplan::core {

class Polynomial {
 public:
  static constexpr int kMaxDegree = 15;

  Polynomial() = default;
  // From ascending coefficients; trailing zeros are trimmed.
  Polynomial(const double* coeffs, int count);
  Polynomial(std::initializer_list<double> coeffs);

  int degree() const { return degree_; }
  double operator[](int i) const { return c_[static_cast<std::size_t>(i)]; }
  const double* data() const { return c_.data(); }

  double Evaluate(double t) const;
  Polynomial Derivative() const;
  Polynomial operator+(const Polynomial& o) const;
  Polynomial operator-(const Polynomial& o) const;
  Polynomial operator*(const Polynomial& o) const;  // degrees must sum to <= kMaxDegree
  Polynomial operator*(double s) const;

  // Real roots in the closed interval [a, b], ascending, written to out (capacity kMaxDegree).
  // Returns the count. The zero polynomial has no isolated roots and returns 0.
  int RealRootsIn(double a, double b, double* out) const;

 private:
  void Trim();
  std::array<double, kMaxDegree + 1> c_{};
  int degree_ = 0;
};

}  // namespace paplan::core
