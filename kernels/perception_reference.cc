#include "paplan/kernels/perception_reference.h"

#include <Eigen/Cholesky>
#include <cmath>

#include "paplan/core/limits.h"

namespace paplan::kernels {

using core::Skew;

int PerceptionSampleCount(double T, double sample_dt) {
  // The input readers keep N within limits::kMaxSamplesPerCandidate (config.cc); saturating
  // here too keeps the double → int conversion defined, and the pose buffers bounded, for any
  // T and sample_dt (NaN included) that reach the kernels another way.
  const double n = std::ceil(T / sample_dt - 1e-9);
  if (!(n >= 1.0)) return 1;
  return n >= core::limits::kMaxSamplesPerCandidate ? core::limits::kMaxSamplesPerCandidate : static_cast<int>(n);
}

PoseSample PoseSampleOf(const core::FlatState& s, double t) {
  PoseSample p;
  p.t = t;
  p.R_WB = s.R_WB;
  p.t_WB = s.position;
  p.v_W = s.velocity;
  p.omega_B = s.omega;
  return p;
}

std::vector<PoseSample> SamplePoses(const core::Trajectory& traj, const core::YawProfile& yaw,
                                    double sample_dt) {
  const double T = traj.duration();
  const int n = PerceptionSampleCount(T, sample_dt);
  std::vector<PoseSample> poses(static_cast<std::size_t>(n));
  for (int j = 1; j <= n; ++j) {
    const double t = j * T / n;
    poses[static_cast<std::size_t>(j - 1)] = PoseSampleOf(core::EvaluateFlat(traj, yaw, t), t);
  }
  return poses;
}

Vec3 FeatureInCamera(const PoseSample& pose, const core::Camera& cam, const Vec3& P_W) {
  const Mat3 R_CW = (pose.R_WB * cam.R_BC).transpose();
  return R_CW * (P_W - pose.R_WB * cam.t_BC - pose.t_WB);
}

Vec3 FeatureCameraVelocity(const PoseSample& pose, const core::Camera& cam, const Vec3& P_C) {
  const Mat3 R_CB = cam.R_BC.transpose();
  const Mat3 R_CW = (pose.R_WB * cam.R_BC).transpose();
  const Mat3 S = Skew(pose.omega_B);
  return -R_CB * S * cam.R_BC * P_C - R_CB * S * cam.t_BC - R_CW * pose.v_W;
}

Vec2 ImageVelocity(const core::Camera& cam, const Vec3& P, const Vec3& Pd) {
  const double z2 = P.z() * P.z();
  return Vec2(cam.fx * (Pd.x() * P.z() - P.x() * Pd.z()) / z2, cam.fy * (Pd.y() * P.z() - P.y() * Pd.z()) / z2);
}

Eigen::Matrix2d BlurCovariance(const Vec2& bdot, double exposure_s, double sigma_px) {
  Eigen::Matrix2d cov = sigma_px * sigma_px * Eigen::Matrix2d::Identity();
  const double speed2 = bdot.squaredNorm();
  if (speed2 > 0.0) {
    const double sigma_par2 = exposure_s * exposure_s * speed2 / 12.0;
    // σ∥² b̄ b̄ᵀ = σ∥²/|ḃ|² ḃ ḃᵀ = (t_exp²/12) ḃ ḃᵀ.
    cov += (sigma_par2 / speed2) * bdot * bdot.transpose();
  }
  return cov;
}

Mat26 FeatureJacobian(const core::Camera& cam, const Vec3& P) {
  const double X = P.x(), Y = P.y(), Z = P.z();
  const double iz = 1.0 / Z, iz2 = iz * iz;
  Mat26 J;
  J << cam.fx * iz, 0.0, -cam.fx * X * iz2, -cam.fx * X * Y * iz2, cam.fx + cam.fx * X * X * iz2, -cam.fx * Y * iz,
      0.0, cam.fy * iz, -cam.fy * Y * iz2, -cam.fy - cam.fy * Y * Y * iz2, cam.fy * X * Y * iz2, cam.fy * X * iz;
  return J;
}

int InformationMatrix(const PoseSample& pose, const core::Camera& cam, const std::vector<Vec3>& features,
                      Mat6* info) {
  info->setZero();
  int visible = 0;
  for (const Vec3& P_W : features) {
    const Vec3 P = FeatureInCamera(pose, cam, P_W);
    if (!(P.z() > cam.z_min && P.z() < cam.z_max)) continue;
    const Vec2 uv = cam.Project(P);
    if (!cam.InImage(uv.x(), uv.y())) continue;
    ++visible;
    const Vec2 bdot = ImageVelocity(cam, P, FeatureCameraVelocity(pose, cam, P));
    const Eigen::Matrix2d W = BlurCovariance(bdot, cam.exposure_s, cam.sigma_px).inverse();
    const Mat26 J = FeatureJacobian(cam, P);
    info->noalias() += J.transpose() * W * J;
  }
  return visible;
}

SampleCost EvaluatePose(const PoseSample& pose, const core::Camera& cam, const std::vector<Vec3>& features,
                        int min_visible_features) {
  SampleCost out;
  out.t = pose.t;
  Mat6 info;
  out.visible = InformationMatrix(pose, cam, features, &info);
  if (out.visible < min_visible_features) return out;
  const Eigen::LLT<Mat6> llt(info);
  if (llt.info() != Eigen::Success) return out;
  const Mat6 cov = llt.solve(Mat6::Identity());
  const Vec3 var = cov.diagonal().head<3>();
  if (!(var.array() > 0.0).all() || !var.allFinite()) return out;
  out.degenerate = false;
  out.pos_std = var.cwiseSqrt();
  return out;
}

PerceptionCost PerceptionCostReference(const std::vector<PoseSample>& poses, const core::Camera& cam,
                                       const std::vector<Vec3>& features, int min_visible_features) {
  PerceptionCost out;
  out.samples.reserve(poses.size());
  double sum = 0.0;
  bool degenerate = poses.empty();
  for (const PoseSample& p : poses) {
    out.samples.push_back(EvaluatePose(p, cam, features, min_visible_features));
    const SampleCost& s = out.samples.back();
    degenerate = degenerate || s.degenerate;
    if (!s.degenerate) sum += s.pos_std.sum();
  }
  out.degenerate = degenerate;
  out.c_perc = degenerate ? kInfiniteCost : sum / (3.0 * static_cast<double>(poses.size()));
  return out;
}

double SpeedCost(const core::Trajectory& traj, const Vec3& goal) {
  const double T = traj.duration();
  return -((goal - traj.Position(0.0)).norm() - (goal - traj.Position(T)).norm()) / T;
}

}  // namespace paplan::kernels
