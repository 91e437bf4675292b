#include "paplan/core/trajectory.h"

#include <gtest/gtest.h>

#include <random>

#include "testing/random_trajectories.h"

namespace paplan::core {
namespace {

TEST(Trajectory, MeetsBoundaryConditionsAndEndsAtRest) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int i = 0; i < 200; ++i) {
    const Vec3 p0(u(rng), u(rng), u(rng)), v0(u(rng), u(rng), u(rng)), a0(u(rng), u(rng), u(rng));
    const Vec3 pf(u(rng), u(rng), u(rng));
    const double T = 0.5 + std::fabs(u(rng));
    const Trajectory tr = Trajectory::MinJerk(p0, v0, a0, pf, T);
    EXPECT_LT((tr.Position(0) - p0).norm(), 1e-12);
    EXPECT_LT((tr.Velocity(0) - v0).norm(), 1e-12);
    EXPECT_LT((tr.Acceleration(0) - a0).norm(), 1e-12);
    EXPECT_LT((tr.Position(T) - pf).norm(), 1e-9);
    EXPECT_LT(tr.Velocity(T).norm(), 1e-9);
    EXPECT_LT(tr.Acceleration(T).norm(), 1e-9);
  }
}

TEST(Trajectory, AlphaBetaGammaAreTheInitialCrackleSnapAndJerk) {
  const Trajectory tr = Trajectory::MinJerk(Vec3(0, 0, 1), Vec3(1, -1, 0), Vec3(0, 0.5, 0), Vec3(3, 1, 2), 2.0);
  EXPECT_LT((tr.Jerk(0.0) - tr.gamma()).norm(), 1e-12);
  EXPECT_LT((tr.Snap(0.0) - tr.beta()).norm(), 1e-12);
  EXPECT_LT((tr.Derivative(0.0, 5) - tr.alpha()).norm(), 1e-12);
  // The fifth derivative is constant.
  EXPECT_LT((tr.Derivative(1.3, 5) - tr.alpha()).norm(), 1e-12);
}

TEST(Trajectory, DerivativesMatchCentralFiniteDifferences) {
  std::mt19937_64 rng(2);
  const double h = 1e-5;
  for (int i = 0; i < 100; ++i) {
    const Trajectory tr = testing::RandomTrajectory(rng);
    const double t = 0.1 + 0.8 * tr.duration() * (i % 10) / 10.0;
    for (int order = 0; order < 4; ++order) {
      const Vec3 fd = (tr.Derivative(t + h, order) - tr.Derivative(t - h, order)) / (2 * h);
      const Vec3 an = tr.Derivative(t, order + 1);
      EXPECT_LT((fd - an).norm(), 1e-5 * std::max(1.0, an.norm())) << "order " << order << " t " << t;
    }
  }
}

TEST(Trajectory, TransformedIsTheRigidImageOfThePath) {
  std::mt19937_64 rng(3);
  const Trajectory tr = testing::RandomTrajectory(rng);
  const Mat3 R = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  const Vec3 t0(0.3, -1.0, 2.0);
  const Trajectory tc = tr.Transformed(R, t0);
  for (double t = 0; t <= tr.duration(); t += 0.1) {
    EXPECT_LT((tc.Position(t) - R * (tr.Position(t) - t0)).norm(), 1e-12);
    EXPECT_LT((tc.Velocity(t) - R * tr.Velocity(t)).norm(), 1e-12);
  }
}

TEST(Trajectory, RemainderContinuesTheSameMotion) {
  std::mt19937_64 rng(4);
  const Trajectory tr = testing::RandomTrajectory(rng);
  const double t0 = 0.37 * tr.duration();
  const Trajectory rest = tr.Remainder(t0);
  EXPECT_NEAR(rest.duration(), tr.duration() - t0, 1e-15);
  for (double tau = 0; tau <= rest.duration(); tau += 0.05)
    for (int k = 0; k < 4; ++k) EXPECT_LT((rest.Derivative(tau, k) - tr.Derivative(t0 + tau, k)).norm(), 1e-9);
}

TEST(Trajectory, DotGivesTheProjectedPolynomial) {
  std::mt19937_64 rng(5);
  const Trajectory tr = testing::RandomTrajectory(rng);
  const Vec3 n(0.2, -0.5, 0.8);
  const Polynomial p = tr.Dot(n, 1, 0.25);
  for (double t = 0; t <= tr.duration(); t += 0.3) EXPECT_NEAR(p.Evaluate(t), n.dot(tr.Velocity(t)) + 0.25, 1e-12);
}

}  // namespace
}  // namespace paplan::core
