// Bernstein form and root isolation (core/bezier.h), against direct evaluation, dense sampling
// and the float64 reference root finder Polynomial::RealRootsIn.
#include "paplan/core/bezier.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "paplan/core/polynomial.h"
#include "testing/random_trajectories.h"

namespace paplan::core {
namespace {

double BernsteinValue(const double* B, int n, double tau) {
  static const double kBinom[6][6] = {{1}, {1, 1}, {1, 2, 1}, {1, 3, 3, 1}, {1, 4, 6, 4, 1}, {1, 5, 10, 10, 5, 1}};
  double s = 0.0;
  for (int i = 0; i <= n; ++i) s += B[i] * kBinom[n][i] * std::pow(tau, i) * std::pow(1.0 - tau, n - i);
  return s;
}

TEST(Bezier, ControlPointsReproduceTheTrajectoryOnAnyInterval) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const Trajectory traj = testing::RandomTrajectory(rng);
    const double T = traj.duration();
    const double a = T * u01(rng) * 0.8, b = a + (T - a) * (0.05 + 0.95 * u01(rng));
    for (int axis = 0; axis < 3; ++axis) {
      double P[6];
      AxisBezier(traj, axis, a, b, P);
      EXPECT_NEAR(P[0], traj.Position(a)[axis], 1e-9);
      EXPECT_NEAR(P[5], traj.Position(b)[axis], 1e-9);
      for (int k = 0; k <= 20; ++k) {
        const double tau = k / 20.0;
        EXPECT_NEAR(BernsteinValue(P, 5, tau), traj.Position(a + (b - a) * tau)[axis], 1e-9);
      }
    }
  }
}

TEST(Bezier, ToBernsteinMatchesEvaluationForEveryDegree) {
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> uc(-3.0, 3.0);
  for (int n = 0; n <= 5; ++n) {
    for (int trial = 0; trial < 50; ++trial) {
      double c[6];
      for (int k = 0; k <= n; ++k) c[k] = uc(rng);
      const Polynomial p(c, n + 1);
      const double a = uc(rng), b = a + 0.1 + std::fabs(uc(rng));
      double B[6];
      ToBernstein(c, n, a, b, B);
      for (int k = 0; k <= 10; ++k) {
        const double tau = k / 10.0;
        EXPECT_NEAR(BernsteinValue(B, n, tau), p.Evaluate(a + (b - a) * tau), 1e-9 * (1.0 + std::fabs(p.Evaluate(a + (b - a) * tau))));
      }
    }
  }
}

TEST(Bezier, SpeedBoundIsAnUpperBoundOnTheSampledSpeed) {
  std::mt19937_64 rng(13);
  for (int trial = 0; trial < 300; ++trial) {
    const Trajectory traj = testing::RandomTrajectory(rng);
    const double bound = SpeedBound(traj);
    double sampled = 0.0;
    for (int k = 0; k <= 1000; ++k) sampled = std::max(sampled, traj.Velocity(traj.duration() * k / 1000.0).norm());
    EXPECT_GE(bound, sampled * (1.0 - 1e-12));
  }
}

// Sign changes of p on a dense grid: the oracle for the roots where a polynomial crosses zero.
std::vector<double> SampledCrossings(const Polynomial& p, double a, double b, int n) {
  std::vector<double> out;
  double prev = p.Evaluate(a);
  for (int k = 1; k <= n; ++k) {
    const double t = a + (b - a) * k / n, v = p.Evaluate(t);
    if ((prev < 0.0) != (v < 0.0) && prev != 0.0 && v != 0.0) out.push_back(t);
    prev = v;
  }
  return out;
}

TEST(BernsteinRoots, FindsEverySignChangeThatDenseSamplingSees) {
  std::mt19937_64 rng(14);
  std::uniform_real_distribution<double> ur(-1.0, 1.0);
  int checked = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const int n = 1 + trial % 5;
    // Random real roots (some inside [0, 1], some outside) times a random scale.
    double c[6] = {1.0, 0, 0, 0, 0, 0};
    Polynomial p{1.0};
    for (int k = 0; k < n; ++k) p = p * Polynomial{-(0.5 + 0.8 * ur(rng)), 1.0};
    p = p * (0.1 + 10.0 * std::fabs(ur(rng)));
    for (int k = 0; k <= n; ++k) c[k] = p[k];
    double B[6], roots[5];
    ToBernstein(c, p.degree(), 0.0, 1.0, B);
    const int nr = BernsteinRoots(B, p.degree(), 0.0, 1.0, roots);
    const std::vector<double> sampled = SampledCrossings(p, 0.0, 1.0, 20000);
    // Every sampled crossing has a reported root within one grid step.
    for (double s : sampled) {
      bool near = false;
      for (int i = 0; i < nr; ++i) near = near || std::fabs(roots[i] - s) <= 1.0 / 20000 + 1e-9;
      EXPECT_TRUE(near) << "trial " << trial << " missed a crossing at " << s;
    }
    // Every reported root is a zero of p (to rounding) and agrees with the reference finder.
    double ref[Polynomial::kMaxDegree];
    const int nref = p.RealRootsIn(0.0, 1.0, ref);
    for (int i = 0; i < nr; ++i) {
      EXPECT_LE(std::fabs(p.Evaluate(roots[i])), 1e-8) << "trial " << trial;
      double nearest = 1e300;
      for (int j = 0; j < nref; ++j) nearest = std::min(nearest, std::fabs(ref[j] - roots[i]));
      EXPECT_LE(nearest, 1e-6) << "trial " << trial << " root " << roots[i];
      if (i > 0) {
        EXPECT_GE(roots[i], roots[i - 1]);
      }
    }
    checked += static_cast<int>(sampled.size());
  }
  EXPECT_GT(checked, 3000);
}

TEST(BernsteinRoots, IgnoresATouchingRootAtTheEndLikeAMinJerkDepthRate) {
  // Ż of a min-jerk trajectory ending at rest has a double root at T: no sign change there.
  const Trajectory traj = Trajectory::MinJerk(Vec3::Zero(), Vec3(0, 0, 2), Vec3::Zero(), Vec3(0, 0, 2.5), 2.0);
  const Polynomial dz = traj.Axis(2, 1);
  double c[6] = {};
  for (int k = 0; k <= dz.degree(); ++k) c[k] = dz[k];
  double B[6], roots[5];
  ToBernstein(c, 4, 0.0, 2.0, B);
  const int nr = BernsteinRoots(B, 4, 0.0, 2.0, roots);
  for (int i = 0; i < nr; ++i) EXPECT_LT(roots[i], 2.0 - 1e-6);
  // It overshoots 2.5 m and comes back: exactly one interior sign change of Ż.
  EXPECT_EQ(static_cast<int>(SampledCrossings(dz, 0.0, 2.0 - 1e-3, 100000).size()), nr);
}

TEST(BernsteinRoots, NearestRootComesFromTheRequestedEnd) {
  const Polynomial p = Polynomial{-0.2, 1.0} * Polynomial{-0.5, 1.0} * Polynomial{-0.8, 1.0};
  double c[6] = {p[0], p[1], p[2], p[3]}, B[6];
  ToBernstein(c, 3, 0.0, 1.0, B);
  double r;
  ASSERT_TRUE(BernsteinNearestRoot(B, 3, 0.0, 1.0, true, &r));
  EXPECT_NEAR(r, 0.8, 1e-10);
  ASSERT_TRUE(BernsteinNearestRoot(B, 3, 0.0, 1.0, false, &r));
  EXPECT_NEAR(r, 0.2, 1e-10);
  const Polynomial q{1.0, 0.0, 1.0};  // no real root
  double cq[6] = {1.0, 0.0, 1.0}, Bq[6];
  ToBernstein(cq, 2, -1.0, 1.0, Bq);
  EXPECT_FALSE(BernsteinNearestRoot(Bq, 2, -1.0, 1.0, true, &r));
  (void)q;
}

}  // namespace
}  // namespace paplan::core
