// Tests of tools/sim/depth_camera.cc against analytic ray casts of planes and boxes.
#include "sim/depth_camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <opencv2/core.hpp>

#include "testing/sim_geometry_oracles.h"

namespace paplan::sim {
namespace {


DepthCameraOptions Noiseless() {
  DepthCameraOptions o;
  o.noise_coeff_per_m = 0.0;
  o.dropout_rate = 0.0;
  return o;
}

// The camera looking along world +x from `at` (body yaw `yaw`, level) with the SPEC §1 mount.
void ForwardCamera(const DepthCameraOptions& o, double yaw, Mat3* R_WC) {
  *R_WC = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix() * o.camera.R_BC;
}

World WallAt(double x) {
  World w("wall");
  w.AddPlane(VerticalPlane(Vec3(x, 0.0, 0.0), -Vec3::UnitX(), 100.0, 100.0), 0.0, "wall");
  EXPECT_TRUE(w.Build(1).ok());
  return w;
}

TEST(SimDepthCamera, RenderOfAFrontoParallelWallIsItsDistanceEverywhere) {
  const DepthCameraOptions o = Noiseless();
  const World w = WallAt(5.0);
  Mat3 R_WC;
  ForwardCamera(o, 0.0, &R_WC);
  const DepthFrame f = RenderDepth(w, o, R_WC, Vec3(1.0, 0.3, 1.2), 1);
  ASSERT_EQ(f.width, 160);
  ASSERT_EQ(f.height, 120);
  double worst = 0.0;
  for (int v = 0; v < f.height; ++v)
    for (int u = 0; u < f.width; ++u) worst = std::max(worst, std::abs(f.at(u, v) - 4.0));
  EXPECT_LT(worst, 1e-5) << "float32 ray casting";
}

TEST(SimDepthCamera, RenderMatchesTheAnalyticDepthOfATiltedPlaneAndABox) {
  World w("scene");
  Plane tilted;
  tilted.center = Vec3(7.0, 0.0, 2.0);
  tilted.u = Vec3(0.0, 4.0, 0.0);
  tilted.v = Vec3(-1.5, 0.0, 2.6);  // perpendicular to u: a wall leaning back
  w.AddPlane(tilted, 0.0, "tilted");
  Box box;
  box.center = Vec3(3.5, -0.4, 1.0);
  box.half = Vec3(0.4, 0.5, 0.9);
  w.AddBox(box, 0.0, "box");
  ASSERT_TRUE(w.Build(1).ok());
  const DepthCameraOptions o = Noiseless();
  Mat3 R_WC;
  ForwardCamera(o, 0.15, &R_WC);
  R_WC = R_WC * Eigen::AngleAxisd(0.1, Vec3::UnitX()).toRotationMatrix();  // tilted down a little
  const Vec3 c(0.0, 0.2, 1.3);
  const DepthFrame f = RenderDepth(w, o, R_WC, c, 1);
  const core::Camera& cam = o.camera;
  // Analytic depth and which surface each pixel sees (0 none, 1 plane, 2 box).
  std::vector<double> depth(static_cast<std::size_t>(cam.width * cam.height));
  std::vector<int> label(depth.size());
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      const Vec3 d = R_WC * Vec3((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
      const double tp = testing::RayRectangle(tilted, c, d), tb = testing::RayBoxEntry(box, c, d);
      const std::size_t i = static_cast<std::size_t>(v * cam.width + u);
      depth[i] = std::min(tp, tb);
      label[i] = std::isinf(depth[i]) ? 0 : (tb < tp ? 2 : 1);
    }
  int compared = 0, box_pixels = 0, plane_pixels = 0;
  double worst = 0.0;
  for (int v = 1; v + 1 < cam.height; ++v)
    for (int u = 1; u + 1 < cam.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v * cam.width + u);
      bool interior = true;  // silhouettes are a matter of float rounding: compare inside them
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du) interior = interior && label[i + dv * cam.width + du] == label[i];
      if (!interior) continue;
      ++compared;
      if (label[i] == 0) {
        EXPECT_EQ(f.at(u, v), 0.0f) << u << "," << v;
        continue;
      }
      (label[i] == 2 ? box_pixels : plane_pixels)++;
      worst = std::max(worst, std::abs(f.at(u, v) - depth[i]) / depth[i]);
    }
  EXPECT_GT(compared, 0.9 * cam.width * cam.height);
  EXPECT_GT(box_pixels, 1000);
  EXPECT_GT(plane_pixels, 1000);
  EXPECT_LT(worst, 1e-5);
  std::printf("max relative depth error over %d pixels: %.2e\n", compared, worst);
}

TEST(SimDepthCamera, NoiseIsUnbiasedWithAStandardDeviationProportionalToDepthSquared) {
  DepthCameraOptions o = Noiseless();
  o.noise_coeff_per_m = 0.01;
  Mat3 R_WC;
  ForwardCamera(o, 0.0, &R_WC);
  for (double Z : {2.0, 6.0}) {
    const DepthFrame f = RenderDepth(WallAt(Z), o, R_WC, Vec3::Zero(), 42);
    double sum = 0.0, sum2 = 0.0;
    const double n = static_cast<double>(f.metres.size());
    for (float z : f.metres) {
      const double e = (z - Z) / (o.noise_coeff_per_m * Z * Z);
      sum += e;
      sum2 += e * e;
    }
    const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
    EXPECT_NEAR(mean, 0.0, 4.0 / std::sqrt(n)) << "Z=" << Z;
    EXPECT_NEAR(sd, 1.0, 0.03) << "Z=" << Z << " seed 42";
  }
}

TEST(SimDepthCamera, DropoutAndRangeLimitsGiveInvalidPixels) {
  DepthCameraOptions o = Noiseless();
  o.dropout_rate = 0.2;
  Mat3 R_WC;
  ForwardCamera(o, 0.0, &R_WC);
  const DepthFrame f = RenderDepth(WallAt(3.0), o, R_WC, Vec3::Zero(), 9);
  int invalid = 0;
  for (float z : f.metres) invalid += z == 0.0f ? 1 : 0;
  const double n = static_cast<double>(f.metres.size());
  EXPECT_NEAR(invalid / n, 0.2, 4.0 * std::sqrt(0.2 * 0.8 / n)) << "seed 9";

  o.dropout_rate = 0.0;
  for (double Z : {0.2, 25.0}) {  // inside min_range_m, beyond max_range_m
    const DepthFrame g = RenderDepth(WallAt(Z), o, R_WC, Vec3::Zero(), 1);
    for (float z : g.metres) ASSERT_EQ(z, 0.0f) << "Z=" << Z;
  }
  // Looking away from the only wall: no hit anywhere.
  ForwardCamera(o, M_PI, &R_WC);
  for (float z : RenderDepth(WallAt(3.0), o, R_WC, Vec3::Zero(), 1).metres) ASSERT_EQ(z, 0.0f);
}

TEST(SimDepthCamera, TheSameSeedRendersTheSameFrame) {
  const DepthCameraOptions o;  // noise and dropout on
  Mat3 R_WC;
  ForwardCamera(o, 0.0, &R_WC);
  const World w = WallAt(4.0);
  const DepthFrame a = RenderDepth(w, o, R_WC, Vec3::Zero(), 5), b = RenderDepth(w, o, R_WC, Vec3::Zero(), 5);
  const DepthFrame c = RenderDepth(w, o, R_WC, Vec3::Zero(), 6);
  EXPECT_EQ(a.metres, b.metres);
  EXPECT_NE(a.metres, c.metres);
}

TEST(SimDepthCamera, ConvertsToMillimetresAndToTheCoreImage) {
  DepthCameraOptions o = Noiseless();
  o.dropout_rate = 0.3;
  Mat3 R_WC;
  ForwardCamera(o, 0.0, &R_WC);
  const DepthFrame f = RenderDepth(WallAt(2.5), o, R_WC, Vec3::Zero(), 3);
  const cv::Mat mm = f.ToMillimetres();
  ASSERT_EQ(mm.type(), CV_16UC1);
  const core::DepthImage img = f.ToDepthImage(core::DepthPolicy());
  int invalid = 0;
  for (int v = 0; v < f.height; ++v)
    for (int u = 0; u < f.width; ++u) {
      const bool valid = f.at(u, v) > 0.0f;
      invalid += valid ? 0 : 1;
      EXPECT_EQ(mm.at<std::uint16_t>(v, u), valid ? 2500 : 0);
      EXPECT_EQ(img.valid(u, v), valid);
      EXPECT_FLOAT_EQ(img.at(u, v), valid ? f.at(u, v) : 0.5f) << "occupied policy: invalid at 0.5 m";
    }
  EXPECT_EQ(img.invalid_count(), invalid);
  EXPECT_GT(invalid, 0);
}

}  // namespace
}  // namespace paplan::sim
