#include "paplan/core/polynomial.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace paplan::core {
namespace {

Polynomial FromRoots(const std::vector<double>& roots, double lead = 1.0) {
  Polynomial p{lead};
  for (double r : roots) p = p * Polynomial{-r, 1.0};
  return p;
}

TEST(Polynomial, EvaluatesAndDifferentiates) {
  const Polynomial p{1.0, -2.0, 0.5, 3.0};  // 1 − 2t + 0.5t² + 3t³
  EXPECT_DOUBLE_EQ(p.Evaluate(2.0), 1.0 - 4.0 + 2.0 + 24.0);
  const Polynomial d = p.Derivative();
  EXPECT_EQ(d.degree(), 2);
  EXPECT_DOUBLE_EQ(d.Evaluate(2.0), -2.0 + 2.0 + 36.0);
}

TEST(Polynomial, TrimsLeadingZerosSoDegreeIsExact) {
  const Polynomial p{1.0, 2.0, 0.0, 0.0};
  EXPECT_EQ(p.degree(), 1);
  EXPECT_EQ((p - p).degree(), 0);
}

TEST(PolynomialRoots, FindsKnownSimpleRoots) {
  const std::vector<double> truth{-1.5, 0.25, 0.3, 2.0, 3.75};
  const Polynomial p = FromRoots(truth, -2.0);
  double r[Polynomial::kMaxDegree];
  const int n = p.RealRootsIn(-10.0, 10.0, r);
  ASSERT_EQ(n, 5);
  for (int i = 0; i < n; ++i) EXPECT_NEAR(r[i], truth[static_cast<std::size_t>(i)], 1e-12);
}

TEST(PolynomialRoots, RestrictsToTheInterval) {
  const Polynomial p = FromRoots({-1.0, 0.5, 2.0});
  double r[Polynomial::kMaxDegree];
  ASSERT_EQ(p.RealRootsIn(0.0, 1.0, r), 1);
  EXPECT_NEAR(r[0], 0.5, 1e-14);
  EXPECT_EQ(p.RealRootsIn(0.6, 1.9, r), 0);
}

TEST(PolynomialRoots, ReportsADoubleRootWhereThePolynomialTouchesZero) {
  const Polynomial p = FromRoots({1.0, 1.0, 3.0});  // touches at 1, crosses at 3
  double r[Polynomial::kMaxDegree];
  const int n = p.RealRootsIn(0.0, 4.0, r);
  ASSERT_EQ(n, 2);
  EXPECT_NEAR(r[0], 1.0, 1e-7);
  EXPECT_NEAR(r[1], 3.0, 1e-12);
}

TEST(PolynomialRoots, SeparatesCloseRoots) {
  const Polynomial p = FromRoots({1.0, 1.0 + 1e-6, 2.0});
  double r[Polynomial::kMaxDegree];
  const int n = p.RealRootsIn(0.0, 3.0, r);
  ASSERT_EQ(n, 3);
  EXPECT_NEAR(r[0], 1.0, 1e-9);
  EXPECT_NEAR(r[1], 1.0 + 1e-6, 1e-9);
}

TEST(PolynomialRoots, HasNoRootsForPositivePolynomials) {
  const Polynomial p{1.0, 0.0, 1.0};  // 1 + t²
  double r[Polynomial::kMaxDegree];
  EXPECT_EQ(p.RealRootsIn(-5.0, 5.0, r), 0);
}

// Oracle: dense sampling. Every sign change between samples must contain a reported root, and
// every reported root must be a zero of p (relative to p's scale on the interval).
TEST(PolynomialRoots, AgreesWithDenseSamplingOnRandomPolynomials) {
  std::mt19937_64 rng(20261213);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int checked_sign_changes = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const int degree = 1 + trial % 10;
    double c[11];
    for (int i = 0; i <= degree; ++i) c[i] = u(rng) * std::pow(10.0, 2.0 * u(rng));
    const Polynomial p(c, degree + 1);
    const double a = -3.0 * std::fabs(u(rng)), b = 3.0 * std::fabs(u(rng)) + 0.1;
    double roots[Polynomial::kMaxDegree];
    const int n = p.RealRootsIn(a, b, roots);
    SCOPED_TRACE(::testing::Message() << "trial " << trial << " seed 20261213");
    ASSERT_LE(n, p.degree());
    EXPECT_TRUE(std::is_sorted(roots, roots + n));
    double scale = 0.0;
    const int kSamples = 4000;
    std::vector<double> ts(kSamples + 1), fs(kSamples + 1);
    for (int i = 0; i <= kSamples; ++i) {
      ts[static_cast<std::size_t>(i)] = a + (b - a) * i / kSamples;
      fs[static_cast<std::size_t>(i)] = p.Evaluate(ts[static_cast<std::size_t>(i)]);
      scale = std::max(scale, std::fabs(fs[static_cast<std::size_t>(i)]));
    }
    for (int i = 0; i < n; ++i) {
      EXPECT_GE(roots[i], a);
      EXPECT_LE(roots[i], b);
      EXPECT_LE(std::fabs(p.Evaluate(roots[i])), 1e-9 * std::max(scale, 1.0)) << "root " << roots[i];
    }
    for (int i = 0; i < kSamples; ++i) {
      const double f0 = fs[static_cast<std::size_t>(i)], f1 = fs[static_cast<std::size_t>(i + 1)];
      if (f0 == 0.0 || f1 == 0.0 || (f0 < 0.0) == (f1 < 0.0)) continue;
      ++checked_sign_changes;
      const double lo = ts[static_cast<std::size_t>(i)], hi = ts[static_cast<std::size_t>(i + 1)];
      const bool found = std::any_of(roots, roots + n, [&](double r) { return r >= lo - 1e-12 && r <= hi + 1e-12; });
      EXPECT_TRUE(found) << "sign change in [" << lo << ", " << hi << "] without a root";
    }
  }
  EXPECT_GT(checked_sign_changes, 1000);
}

}  // namespace
}  // namespace paplan::core
