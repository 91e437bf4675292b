// Tests of tools/sim/feature_sensor.cc: visibility, occlusion and the blur noise model.
#include "sim/feature_sensor.h"

#include <gtest/gtest.h>

#include <cmath>

#include "testing/sim_geometry_oracles.h"

namespace paplan::sim {
namespace {

World TexturedWall(double x, double density, bool with_box) {
  World w("wall");
  w.AddPlane(VerticalPlane(Vec3(x, 0.0, 1.5), -Vec3::UnitX(), 6.0, 3.0), density, "wall");
  if (with_box) {
    Box b;
    b.center = Vec3(0.5 * x, 0.3, 1.2);
    b.half = Vec3(0.2, 0.5, 0.4);
    w.AddBox(b, 0.0, "box");
  }
  EXPECT_TRUE(w.Build(2).ok());
  return w;
}

kernels::PoseSample PoseAt(const Vec3& p, double yaw) {
  kernels::PoseSample s;
  s.t_WB = p;
  s.R_WB = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
  return s;
}

TEST(SimFeatureSensor, ObservesExactlyTheLandmarksInViewThatNothingOccludes) {
  const World w = TexturedWall(4.0, 8.0, true);
  FeatureSensorOptions o;
  o.camera.sigma_px = 0.0;
  const kernels::PoseSample pose = PoseAt(Vec3(0.0, 0.0, 1.2), 0.0);
  Rng rng(1);
  const FeatureFrame f = ObserveFeatures(w, o, pose, rng);
  std::vector<char> seen(w.landmarks().size(), 0);
  for (const FeatureObservation& obs : f.observations) seen[static_cast<std::size_t>(obs.id)] = 1;
  const Box& box = w.primitives()[1].box;
  int in_view = 0, occluded = 0, mismatches = 0;
  for (std::size_t k = 0; k < w.landmarks().size(); ++k) {
    const Vec3 P = kernels::FeatureInCamera(pose, o.camera, w.landmarks()[k].position);
    const Vec2 uv = o.camera.Project(P);
    const bool in_fov = P.z() > o.camera.z_min && P.z() < o.camera.z_max && o.camera.InImage(uv.x(), uv.y());
    const Vec3 X = w.landmarks()[k].position;
    const bool hidden = std::isfinite(testing::RayBoxEntry(box, pose.t_WB, X - pose.t_WB, 1.0));
    in_view += in_fov ? 1 : 0;
    occluded += in_fov && hidden ? 1 : 0;
    mismatches += (in_fov && !hidden) != static_cast<bool>(seen[k]) ? 1 : 0;
  }
  EXPECT_GT(in_view, 100);
  EXPECT_GT(occluded, 5);
  EXPECT_EQ(mismatches, 0) << in_view << " in view, " << occluded << " behind the box";
  for (const FeatureObservation& obs : f.observations) EXPECT_EQ(obs.uv, obs.uv_true) << "σ_n = 0 at rest";
}

TEST(SimFeatureSensor, SeesNothingFromBehindASurfaceOrBeyondTheDepthRange) {
  FeatureSensorOptions o;
  Rng rng(1);
  // Behind the wall, looking at its back (−x): the features face the other way.
  const World w = TexturedWall(4.0, 8.0, false);
  EXPECT_TRUE(ObserveFeatures(w, o, PoseAt(Vec3(6.0, 0.0, 1.2), M_PI), rng).observations.empty());
  // z_max = 20 m (SPEC §6).
  EXPECT_TRUE(ObserveFeatures(TexturedWall(21.0, 1.0, false), o, PoseAt(Vec3(0.0, 0.0, 1.2), 0.0), rng)
                  .observations.empty());
  EXPECT_FALSE(ObserveFeatures(TexturedWall(19.0, 1.0, false), o, PoseAt(Vec3(0.0, 0.0, 1.2), 0.0), rng)
                   .observations.empty());
}

TEST(SimFeatureSensor, PixelNoiseHasTheBlurCovarianceOfTheTrueImageVelocity) {
  // Monte Carlo against an independent oracle: the image velocity by finite differences of the
  // true projection, and σ² = σ_n² + t_exp²|ḃ|²/12 along it, σ_n² across it.
  const World w = TexturedWall(3.0, 4.0, false);
  FeatureSensorOptions o;
  o.camera.exposure_s = 0.02;
  o.camera.sigma_px = 1.0;
  o.max_blur_px = 0.0;
  kernels::PoseSample pose = PoseAt(Vec3(0.0, 0.0, 1.2), 0.1);
  pose.v_W = Vec3(0.8, 1.2, -0.3);
  pose.omega_B = Vec3(0.4, -0.3, 0.9);
  const double h = 1e-6;
  kernels::PoseSample later = pose;
  later.t_WB += h * pose.v_W;
  later.R_WB = pose.R_WB * Eigen::AngleAxisd(h * pose.omega_B.norm(), pose.omega_B.normalized()).toRotationMatrix();
  Rng rng(123);
  double along = 0.0, across = 0.0;
  long long n = 0;
  double max_blur = 0.0;
  for (int rep = 0; rep < 100; ++rep) {
    for (const FeatureObservation& obs : ObserveFeatures(w, o, pose, rng).observations) {
      const Vec3 X = w.landmarks()[static_cast<std::size_t>(obs.id)].position;
      const Vec2 bdot = (o.camera.Project(kernels::FeatureInCamera(later, o.camera, X)) - obs.uv_true) / h;
      const Vec2 dir = bdot.normalized(), perp(-dir.y(), dir.x());
      const Vec2 e = obs.uv - obs.uv_true;
      const double var_along = 1.0 + o.camera.exposure_s * o.camera.exposure_s * bdot.squaredNorm() / 12.0;
      along += e.dot(dir) * e.dot(dir) / var_along;
      across += e.dot(perp) * e.dot(perp);
      max_blur = std::max(max_blur, o.camera.exposure_s * bdot.norm());
      ++n;
    }
  }
  ASSERT_GT(n, 5000);
  EXPECT_GT(max_blur, 10.0) << "the motion must blur for this test to mean anything";
  const double tol = 5.0 * std::sqrt(2.0 / n);  // 5 σ of a variance estimate
  EXPECT_NEAR(along / n, 1.0, tol) << "seed 123, n=" << n;
  EXPECT_NEAR(across / n, 1.0, tol) << "seed 123, n=" << n;
}

TEST(SimFeatureSensor, TheRightPixelSharesTheLeftNoiseButForTheMatchingError) {
  const World w = TexturedWall(4.0, 15.0, false);
  FeatureSensorOptions o;
  o.stereo_matching_sigma_px = 0.5;
  const kernels::PoseSample pose = PoseAt(Vec3(0.0, 0.0, 1.2), 0.0);
  Rng rng(8);
  double sum2 = 0.0;
  int n = 0;
  for (const FeatureObservation& obs : ObserveFeatures(w, o, pose, rng).observations) {
    if (!obs.has_right) continue;
    const Vec3 P = kernels::FeatureInCamera(pose, o.camera, w.landmarks()[static_cast<std::size_t>(obs.id)].position);
    const Vec2 right_true = o.camera.Project(P - Vec3(o.stereo_baseline_m, 0.0, 0.0));
    const Vec2 d = (obs.uv_right - right_true) - (obs.uv - obs.uv_true);
    sum2 += d.squaredNorm();
    ++n;
  }
  ASSERT_GT(n, 200);
  EXPECT_NEAR(std::sqrt(sum2 / (2.0 * n)), 0.5, 0.05) << "seed 8";
}

TEST(SimFeatureSensor, ATrackerLosesFeaturesSmearedBeyondTheBlurLimit) {
  const World w = TexturedWall(3.0, 4.0, false);
  FeatureSensorOptions o;
  o.camera.exposure_s = 0.02;
  kernels::PoseSample pose = PoseAt(Vec3(0.0, 0.0, 1.2), 0.0);
  pose.omega_B = Vec3(0.0, 0.0, 2.0);  // yawing at 2 rad/s: about 386·2·0.02 = 15 px of blur
  Rng rng(4);
  o.max_blur_px = 0.0;
  const FeatureFrame all = ObserveFeatures(w, o, pose, rng);
  o.max_blur_px = 10.0;
  const FeatureFrame kept = ObserveFeatures(w, o, pose, rng);
  EXPECT_EQ(all.lost_to_blur, 0);
  EXPECT_GT(kept.lost_to_blur, 0);
  EXPECT_EQ(kept.observations.size() + static_cast<std::size_t>(kept.lost_to_blur), all.observations.size());
  for (const FeatureObservation& obs : kept.observations) EXPECT_LE(obs.blur_px, 10.0);
}

}  // namespace
}  // namespace paplan::sim
