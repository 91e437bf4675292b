#include "sim/feature_sensor.h"

#include <Eigen/Eigenvalues>
#include <cmath>

namespace paplan::sim {

Status FeatureSensorOptions::Validate() const {
  Status s = camera.Validate("vio_camera");
  if (!s.ok()) return s;
  if (!(stereo_baseline_m >= 0.0)) return Status::InvalidArgument("features.stereo_baseline_m: must be >= 0");
  if (!(stereo_matching_sigma_px >= 0.0))
    return Status::InvalidArgument("features.stereo_matching_sigma_px: must be >= 0");
  if (!(max_blur_px >= 0.0)) return Status::InvalidArgument("features.max_blur_px: must be >= 0");
  if (!(occlusion_margin_m >= 0.0)) return Status::InvalidArgument("features.occlusion_margin_m: must be >= 0");
  return Status::Ok();
}

namespace {

// A square root of a 2×2 covariance that also works for a singular one (σ_n = 0 at rest).
Eigen::Matrix2d CovarianceSqrt(const Eigen::Matrix2d& cov) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(cov);
  return es.eigenvectors() * es.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
}

}  // namespace

FeatureFrame ObserveFeatures(const World& world, const FeatureSensorOptions& o, const kernels::PoseSample& pose,
                             Rng& rng) {
  const core::Camera& cam = o.camera;
  FeatureFrame frame;
  frame.t = pose.t;
  const Vec3 c_W = pose.t_WB + pose.R_WB * cam.t_BC;  // left camera centre
  const std::vector<Landmark>& landmarks = world.landmarks();
  for (std::size_t k = 0; k < landmarks.size(); ++k) {
    const Landmark& l = landmarks[k];
    const Vec3 P = kernels::FeatureInCamera(pose, cam, l.position);
    if (!(P.z() > cam.z_min && P.z() < cam.z_max)) continue;
    const Vec2 uv = cam.Project(P);
    if (!cam.InImage(uv.x(), uv.y())) continue;
    if (l.normal.dot(c_W - l.position) <= 0.0) continue;  // seen from behind its surface
    if (world.Occluded(c_W, l.position, o.occlusion_margin_m)) continue;

    const Vec2 bdot = kernels::ImageVelocity(cam, P, kernels::FeatureCameraVelocity(pose, cam, P));
    FeatureObservation obs;
    obs.id = static_cast<int>(k);
    obs.uv_true = uv;
    obs.blur_px = cam.exposure_s * bdot.norm();
    // Draw the noise before the blur test so that the random stream does not depend on it.
    const Eigen::Matrix2d cov = kernels::BlurCovariance(bdot, cam.exposure_s, cam.sigma_px);
    const Vec2 common = CovarianceSqrt(cov) * Normal2(rng);
    const Vec2 matching = o.stereo_matching_sigma_px * Normal2(rng);
    if (o.max_blur_px > 0.0 && obs.blur_px > o.max_blur_px) {
      ++frame.lost_to_blur;
      continue;
    }
    obs.uv = uv + common;
    if (o.stereo_baseline_m > 0.0) {
      const Vec3 P_right = P - Vec3(o.stereo_baseline_m, 0.0, 0.0);
      const Vec2 uv_right = cam.Project(P_right);
      if (cam.InImage(uv_right.x(), uv_right.y())) {
        obs.has_right = true;
        obs.uv_right = uv_right + common + matching;
      }
    }
    frame.observations.push_back(obs);
  }
  return frame;
}

}  // namespace paplan::sim
