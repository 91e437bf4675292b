// PositionStdFromInformation against Eigen's dense inverse (SPEC §6).
#include "paplan/kernels/pose_covariance.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <limits>
#include <random>

#include "paplan/core/types.h"

namespace paplan::kernels {
namespace {

void Pack(const core::Mat6& m, double* info) {
  for (int a = 0; a < 6; ++a)
    for (int b = a; b < 6; ++b) info[InfoIndex(a, b)] = m(a, b);
}

TEST(PoseCovariance, InfoIndexEnumeratesTheUpperTriangleRowMajor) {
  int e = 0;
  for (int a = 0; a < 6; ++a)
    for (int b = a; b < 6; ++b) EXPECT_EQ(InfoIndex(a, b), e++);
  EXPECT_EQ(e, kInfoEntries);
}

TEST(PoseCovariance, MatchesTheDenseInverseOfRandomInformationMatrices) {
  std::mt19937_64 rng(4);
  std::normal_distribution<double> n(0.0, 1.0);
  double worst = 0.0;
  for (int trial = 0; trial < 200; ++trial) {
    // Λ = Σ Jᵀ J over a few random 2×6 rows, scaled like pixel Jacobians, plus a scale factor.
    core::Mat6 info = core::Mat6::Zero();
    for (int k = 0; k < 8; ++k) {
      Eigen::Matrix<double, 2, 6> J;
      for (int i = 0; i < 12; ++i) J(i / 6, i % 6) = 100.0 * n(rng);
      info += J.transpose() * J;
    }
    const double scale = 1.0 / 9.0;
    double packed[kInfoEntries], sd[3];
    Pack(info, packed);
    ASSERT_TRUE(PositionStdFromInformation(packed, scale, sd));
    const core::Mat6 cov = (scale * info).inverse();
    for (int i = 0; i < 3; ++i) {
      const double want = std::sqrt(cov(i, i));
      worst = std::max(worst, std::fabs(sd[i] - want) / want);
      EXPECT_NEAR(sd[i], want, 1e-9 * want) << "trial " << trial;
    }
  }
  std::printf("worst relative error %.3g\n", worst);
}

TEST(PoseCovariance, RejectsSingularIndefiniteAndNaNMatrices) {
  double packed[kInfoEntries], sd[3];
  core::Mat6 rank5 = core::Mat6::Zero();
  for (int i = 0; i < 5; ++i) rank5(i, i) = 1.0;  // rotation about z unobservable
  Pack(rank5, packed);
  EXPECT_FALSE(PositionStdFromInformation(packed, 1.0, sd));
  core::Mat6 indefinite = core::Mat6::Identity();
  indefinite(0, 0) = -1.0;
  Pack(indefinite, packed);
  EXPECT_FALSE(PositionStdFromInformation(packed, 1.0, sd));
  Pack(core::Mat6::Identity(), packed);
  packed[InfoIndex(2, 4)] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(PositionStdFromInformation(packed, 1.0, sd));
  Pack(core::Mat6::Identity(), packed);
  ASSERT_TRUE(PositionStdFromInformation(packed, 4.0, sd));
  EXPECT_DOUBLE_EQ(sd[0], 0.5);
}

}  // namespace
}  // namespace paplan::kernels
