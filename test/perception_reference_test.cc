#include "paplan/kernels/perception_reference.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <random>

namespace paplan::kernels {
namespace {

using core::Camera;
using core::Trajectory;
using core::YawProfile;

// A mount that is neither the identity nor symmetric, with a lever arm, so that a transposed
// R_BC (the paper's typo) or a dropped t_BC term shows up.
Camera TiltedCameraWithLeverArm() {
  Camera cam;
  cam.R_BC = Eigen::AngleAxisd(0.2, Vec3(0.3, 1.0, -0.2).normalized()).toRotationMatrix() * cam.R_BC;
  cam.t_BC = Vec3(0.12, -0.03, 0.05);
  return cam;
}

PoseSample PoseAt(const Trajectory& tr, const YawProfile& yaw, double t) {
  return PoseSampleOf(core::EvaluateFlat(tr, yaw, t), t);
}

TEST(FeatureVelocity, MatchesFiniteDifferencesAlongATrajectoryWithALeverArm) {
  const Camera cam = TiltedCameraWithLeverArm();
  const Trajectory tr = Trajectory::MinJerk(Vec3(0, 0, 1), Vec3(1.5, 0.5, 0.2), Vec3(1, -2, 0.5), Vec3(3, 1.5, 1.4), 1.7);
  const Vec3 goal(8, 3, 1.2);
  const YawProfile yaw(tr, goal, 0.0);
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double h = 1e-5;
  double worst_p = 0.0, worst_uv = 0.0;
  for (int i = 0; i < 200; ++i) {
    const double t = 0.05 + 1.6 * (i % 20) / 20.0;
    const Vec3 P_W(6.0 + 2.0 * u(rng), 2.0 * u(rng), 1.0 + u(rng));
    const PoseSample pose = PoseAt(tr, yaw, t);
    const Vec3 Pc = FeatureInCamera(pose, cam, P_W);
    const Vec3 Pc_p = FeatureInCamera(PoseAt(tr, yaw, t + h), cam, P_W);
    const Vec3 Pc_m = FeatureInCamera(PoseAt(tr, yaw, t - h), cam, P_W);
    const Vec3 fd = (Pc_p - Pc_m) / (2 * h);
    const Vec3 an = FeatureCameraVelocity(pose, cam, Pc);
    worst_p = std::max(worst_p, (fd - an).norm());
    EXPECT_LT((fd - an).norm(), 1e-6 * std::max(1.0, an.norm())) << "t " << t;
    if (Pc.z() < 0.5) continue;
    const Vec2 uv_fd = (cam.Project(Pc_p) - cam.Project(Pc_m)) / (2 * h);
    const Vec2 uv = ImageVelocity(cam, Pc, an);
    worst_uv = std::max(worst_uv, (uv_fd - uv).norm());
    EXPECT_LT((uv_fd - uv).norm(), 1e-5 * std::max(1.0, uv.norm())) << "t " << t;
  }
  std::printf("feature velocity vs finite differences: worst %.3g m/s (camera), %.3g px/s (image)\n", worst_p,
              worst_uv);
}

// Oracle: Monte Carlo of the paper's blur model, a point uniformly distributed on the blur line
// of length t_exp |ḃ| plus isotropic Gaussian noise σ_n.
TEST(BlurCovariance, MatchesMonteCarloOfUniformBlurPlusGaussianNoise) {
  const Vec2 bdot(420.0, -260.0);
  const double t_exp = 0.02, sigma = 1.5;
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> along(-0.5, 0.5);
  std::normal_distribution<double> n(0.0, sigma);
  const double L = t_exp * bdot.norm();
  const Vec2 dir = bdot.normalized();
  Eigen::Matrix2d acc = Eigen::Matrix2d::Zero();
  const int M = 400000;
  for (int i = 0; i < M; ++i) {
    const Vec2 x = along(rng) * L * dir + Vec2(n(rng), n(rng));
    acc += x * x.transpose();
  }
  const Eigen::Matrix2d mc = acc / M;
  const Eigen::Matrix2d model = BlurCovariance(bdot, t_exp, sigma);
  std::printf("blur covariance: model [%.3f %.3f; %.3f] vs Monte Carlo [%.3f %.3f; %.3f]\n", model(0, 0), model(0, 1),
              model(1, 1), mc(0, 0), mc(0, 1), mc(1, 1));
  EXPECT_LT((mc - model).norm() / model.norm(), 0.01);
  // At zero image velocity there is no blur.
  EXPECT_LT((BlurCovariance(Vec2::Zero(), t_exp, sigma) - sigma * sigma * Eigen::Matrix2d::Identity()).norm(), 1e-15);
}

TEST(FeatureJacobian, MatchesFiniteDifferencesOfTheLeftPerturbedProjection) {
  const Camera cam;
  const Vec3 P(0.4, -0.3, 2.5);
  const Mat26 J = FeatureJacobian(cam, P);
  const double h = 1e-6;
  for (int k = 0; k < 6; ++k) {
    core::Vec6 xi = core::Vec6::Zero();
    xi[k] = h;
    auto perturbed = [&](const core::Vec6& x) {
      const Vec3 phi = x.tail<3>();
      const Mat3 R = phi.norm() > 0 ? Eigen::AngleAxisd(phi.norm(), phi.normalized()).toRotationMatrix() : Mat3::Identity();
      return cam.Project(R * P + x.head<3>());
    };
    const Vec2 fd = (perturbed(xi) - perturbed(-xi)) / (2 * h);
    EXPECT_LT((fd - J.col(k)).norm(), 1e-4 * std::max(1.0, J.col(k).norm())) << "column " << k;
  }
}

// Weighted Gauss-Newton over a left perturbation, with its own numeric Jacobian: independent
// of FeatureJacobian and InformationMatrix.
Vec3 SolvePoseTranslation(const Camera& cam, const std::vector<Vec3>& P, const std::vector<Vec2>& obs,
                          const std::vector<Eigen::Matrix2d>& W) {
  Mat3 R = Mat3::Identity();
  Vec3 t = Vec3::Zero();
  for (int it = 0; it < 8; ++it) {
    Mat6 H = Mat6::Zero();
    core::Vec6 g = core::Vec6::Zero();
    for (std::size_t k = 0; k < P.size(); ++k) {
      const Vec3 q = R * P[k] + t;
      const Vec2 r = obs[k] - cam.Project(q);
      Mat26 J;
      const double h = 1e-7;
      for (int c = 0; c < 6; ++c) {
        Vec3 d = Vec3::Zero();
        d[c % 3] = h;
        const Vec3 qp = c < 3 ? Vec3(q + d) : Vec3(Eigen::AngleAxisd(h, d.normalized()).toRotationMatrix() * q);
        J.col(c) = (cam.Project(qp) - cam.Project(q)) / h;
      }
      H += J.transpose() * W[k] * J;
      g += J.transpose() * W[k] * r;
    }
    const core::Vec6 dx = H.ldlt().solve(g);
    const Vec3 dphi = dx.tail<3>();
    const Mat3 dR = dphi.norm() > 0 ? Eigen::AngleAxisd(dphi.norm(), dphi.normalized()).toRotationMatrix() : Mat3::Identity();
    R = dR * R;
    t = dR * t + dx.head<3>();
    if (dx.norm() < 1e-12) break;
  }
  return t;
}

TEST(PoseCovariance, IsTheCovarianceOfTheWeightedLeastSquaresPose) {
  Camera cam;
  cam.exposure_s = 0.02;  // long exposure: strongly anisotropic Σ_b, so weighting matters
  cam.sigma_px = 1.0;
  PoseSample pose;
  pose.v_W = Vec3(3.0, 1.0, 0.5);
  pose.omega_B = Vec3(0.5, -0.8, 1.2);
  std::mt19937_64 rng(41);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Vec3> world;
  for (int i = 0; i < 25; ++i) world.emplace_back(3.0 + 1.5 * u(rng), 1.8 * u(rng), 1.2 * u(rng));
  std::vector<Vec3> P;
  std::vector<Eigen::Matrix2d> cov, W;
  for (const Vec3& pw : world) {
    const Vec3 pc = FeatureInCamera(pose, cam, pw);
    const Vec2 uv = cam.Project(pc);
    if (!cam.InImage(uv.x(), uv.y()) || pc.z() <= cam.z_min) continue;
    P.push_back(pc);
    cov.push_back(BlurCovariance(ImageVelocity(cam, pc, FeatureCameraVelocity(pose, cam, pc)), cam.exposure_s,
                                 cam.sigma_px));
    W.push_back(cov.back().inverse());
  }
  ASSERT_GE(P.size(), 15u);
  Mat6 info;
  ASSERT_EQ(InformationMatrix(pose, cam, world, &info), static_cast<int>(P.size()));
  const Mat6 sigma = info.inverse();

  std::normal_distribution<double> n(0.0, 1.0);
  const int M = 1500;
  Eigen::Matrix3d acc = Eigen::Matrix3d::Zero();
  Vec3 mean = Vec3::Zero();
  for (int m = 0; m < M; ++m) {
    std::vector<Vec2> obs;
    for (std::size_t k = 0; k < P.size(); ++k) {
      const Eigen::Matrix2d L = cov[k].llt().matrixL();
      obs.push_back(cam.Project(P[k]) + L * Vec2(n(rng), n(rng)));
    }
    const Vec3 t = SolvePoseTranslation(cam, P, obs, W);
    mean += t;
    acc += t * t.transpose();
  }
  mean /= M;
  const Eigen::Matrix3d mc = acc / M - mean * mean.transpose();
  for (int i = 0; i < 3; ++i) {
    const double rel = std::fabs(std::sqrt(mc(i, i)) / std::sqrt(sigma(i, i)) - 1.0);
    std::printf("axis %d: predicted std %.5f m, Monte Carlo %.5f m (%.1f%%)\n", i, std::sqrt(sigma(i, i)),
                std::sqrt(mc(i, i)), 100.0 * rel);
    // The std of a sample std over M = 1500 draws is about 1.8%; allow 4 sigma.
    EXPECT_LT(rel, 0.075) << "axis " << i << " (seed 41)";
  }
}

std::vector<Vec3> GridInFront(int n, double depth) {
  std::vector<Vec3> f;
  for (int i = 0; i < n; ++i) f.emplace_back(depth, 0.3 * (i % 5) - 0.6, 0.25 * (i / 5) - 0.5);
  return f;
}

TEST(PerceptionDegenerate, NoFeaturesMeansInfiniteCost) {
  const Camera cam;
  std::vector<PoseSample> poses(3);
  const PerceptionCost c = PerceptionCostReference(poses, cam, {}, 6);
  EXPECT_TRUE(c.degenerate);
  EXPECT_TRUE(std::isinf(c.c_perc));
  EXPECT_EQ(c.samples[0].visible, 0);
}

TEST(PerceptionDegenerate, FeaturesBehindTheCameraAreNotVisible) {
  const Camera cam;
  std::vector<Vec3> behind = GridInFront(20, -3.0);  // body x = −3: behind the forward camera
  const SampleCost s = EvaluatePose(PoseSample{}, cam, behind, 6);
  EXPECT_EQ(s.visible, 0);
  EXPECT_TRUE(s.degenerate);
}

TEST(PerceptionDegenerate, TooFewVisibleFeaturesAreDegenerateAndEnoughAreNot) {
  const Camera cam;
  const std::vector<Vec3> five = GridInFront(5, 3.0);
  const SampleCost few = EvaluatePose(PoseSample{}, cam, five, 6);
  EXPECT_EQ(few.visible, 5);
  EXPECT_TRUE(few.degenerate);
  const SampleCost enough = EvaluatePose(PoseSample{}, cam, GridInFront(10, 3.0), 6);
  EXPECT_EQ(enough.visible, 10);
  EXPECT_FALSE(enough.degenerate);
  EXPECT_TRUE(enough.pos_std.allFinite());
  EXPECT_GT(enough.pos_std.minCoeff(), 0.0);
}

TEST(PerceptionDegenerate, CollinearFeaturesGiveASingularInformationMatrix) {
  const Camera cam;
  std::vector<Vec3> line;
  for (int i = 0; i < 12; ++i) line.emplace_back(3.0, 0.0, 0.0);  // the same point twelve times
  const SampleCost s = EvaluatePose(PoseSample{}, cam, line, 6);
  EXPECT_EQ(s.visible, 12);
  EXPECT_TRUE(s.degenerate);
}

TEST(PerceptionCost, SamplesAtTheSpecTimesAndAveragesTheStds) {
  EXPECT_EQ(PerceptionSampleCount(2.0, 1.0 / 15.0), 30);
  EXPECT_EQ(PerceptionSampleCount(0.01, 1.0 / 15.0), 1);
  EXPECT_EQ(PerceptionSampleCount(1.0, 0.3), 4);
  const Trajectory tr = Trajectory::MinJerk(Vec3(0, 0, 1), Vec3::Zero(), Vec3::Zero(), Vec3(1, 0, 1), 2.0);
  const YawProfile yaw(tr, Vec3(10, 0, 1), 0.0);
  const auto poses = SamplePoses(tr, yaw, 1.0 / 15.0);
  ASSERT_EQ(poses.size(), 30u);
  EXPECT_NEAR(poses.front().t, 2.0 / 30.0, 1e-15);
  EXPECT_EQ(poses.back().t, 2.0);
  std::vector<Vec3> wall;  // a 10 x 6 grid on a wall 6 m ahead
  for (int i = 0; i < 60; ++i) wall.emplace_back(6.0, -2.0 + 0.4 * (i % 10), 0.2 + 0.3 * (i / 10));
  const PerceptionCost c = PerceptionCostReference(poses, Camera{}, wall, 6);
  ASSERT_FALSE(c.degenerate);
  double sum = 0.0;
  for (const SampleCost& s : c.samples) sum += s.pos_std.x() + s.pos_std.y() + s.pos_std.z();
  EXPECT_NEAR(c.c_perc, sum / 90.0, 1e-15);
}

TEST(PerceptionCost, LongerExposureRaisesTheCostOfAFastTrajectory) {
  // Sideways at 3 m/s past a wall 8 m ahead: image motion of ~150 px/s, a few pixels of blur at 20 ms.
  const Trajectory fast = Trajectory::MinJerk(Vec3(0, 0, 1), Vec3(0, 3, 0), Vec3::Zero(), Vec3(1, 2.5, 1), 1.5);
  const YawProfile yaw(fast, Vec3(20, 0, 1), 0.0);
  const auto poses = SamplePoses(fast, yaw, 1.0 / 15.0);
  std::vector<Vec3> wall;
  for (int i = 0; i < 200; ++i) wall.emplace_back(8.0, -3.0 + 0.3 * (i % 20), 0.0 + 0.2 * (i / 20));
  Camera sunny, dark;
  sunny.exposure_s = 0.05e-3;
  dark.exposure_s = 20e-3;
  const double c_sunny = PerceptionCostReference(poses, sunny, wall, 6).c_perc;
  const double c_dark = PerceptionCostReference(poses, dark, wall, 6).c_perc;
  // With σ_n = 3 px dominating, blur adds about 2% here: small, but at k_perc = 100 it moves c_tot
  // by a few tenths, as much as c_speed separates neighbouring candidates.
  EXPECT_GT(c_dark, 1.01 * c_sunny);
  EXPECT_LT(c_dark, 1.5 * c_sunny);
}

TEST(SpeedCost, IsMinusTheMeanSpeedTowardsTheGoal) {
  const Trajectory tr = Trajectory::MinJerk(Vec3(0, 0, 1), Vec3::Zero(), Vec3::Zero(), Vec3(3, 0, 1), 2.0);
  EXPECT_NEAR(SpeedCost(tr, Vec3(10, 0, 1)), -1.5, 1e-12);
  EXPECT_NEAR(SpeedCost(tr, Vec3(-10, 0, 1)), 1.5, 1e-12);
  EXPECT_EQ(TotalCost(0.0, kInfiniteCost, -1.5), -1.5);
  EXPECT_EQ(TotalCost(100.0, 0.01, -1.5), -0.5);
}

}  // namespace
}  // namespace paplan::kernels
