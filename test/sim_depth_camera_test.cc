// Tests of tools/sim/depth_camera.cc against analytic ray casts of planes and boxes.
#include "sim/depth_camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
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

// --- the named sensor models -------------------------------------------------------------

TEST(SimDepthCamera, TheNamedSensorModelsAndABadName) {
  const DepthCameraOptions d = DepthSensorModel("default").value(), plain;
  EXPECT_EQ(d.noise_coeff_per_m, plain.noise_coeff_per_m);
  EXPECT_EQ(d.dropout_rate, plain.dropout_rate);
  EXPECT_EQ(d.stereo_baseline_m, 0.0) << "the default has no stereo holes";
  const DepthCameraOptions ideal = DepthSensorModel("ideal").value();
  EXPECT_EQ(ideal.noise_coeff_per_m, 0.0);
  EXPECT_EQ(ideal.dropout_rate, 0.0);
  const DepthCameraOptions d435 = DepthSensorModel("d435").value();
  EXPECT_EQ(d435.model, "d435");
  EXPECT_EQ(d435.noise_coeff_per_m, 0.005);
  EXPECT_EQ(d435.stereo_baseline_m, 0.05);
  EXPECT_EQ(d435.min_range_m, 0.3);
  EXPECT_TRUE(d435.Validate().ok());
  const auto bad = DepthSensorModel("kinect");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("default|ideal|d435"), std::string::npos) << bad.status().message();
  DepthCameraOptions neg = d435;
  neg.stereo_baseline_m = -0.1;
  EXPECT_NE(neg.Validate().message().find("stereo_baseline_m"), std::string::npos);
}

// On a flat wall that fills the view there is no discontinuity: the D435 model loses only its
// random drop-outs, and its noise is unbiased with σ = 0.005 Z² (4.5 cm at 3 m).
TEST(SimDepthCamera, TheD435ModelOnAFlatWallHasStereoNoiseAndNoHoles) {
  const DepthCameraOptions o = DepthSensorModel("d435").value();
  Mat3 R_WC;
  ForwardCamera(o, 0.0, &R_WC);
  const double Z = 3.0;
  double sum = 0.0, sum2 = 0.0;
  int valid = 0, total = 0;
  for (std::uint64_t seed : {11u, 12u, 13u}) {  // three frames: 57,600 pixels
    const DepthFrame f = RenderDepth(WallAt(Z), o, R_WC, Vec3::Zero(), seed);
    for (float z : f.metres) {
      ++total;
      if (z == 0.0f) continue;
      ++valid;
      sum += z - Z;
      sum2 += (z - Z) * (z - Z);
    }
  }
  const double mean = sum / valid, sd = std::sqrt(sum2 / valid - mean * mean);
  std::printf("d435 on a wall at %.1f m: %d of %d valid, bias %.2e m, σ %.4f m (model %.4f)\n", Z, valid, total, mean,
              sd, 0.005 * Z * Z);
  EXPECT_NEAR(static_cast<double>(valid) / total, 0.99, 4.0 * std::sqrt(0.01 * 0.99 / total)) << "seeds 11-13";
  EXPECT_NEAR(mean, 0.0, 4.0 * 0.045 / std::sqrt(valid));
  EXPECT_NEAR(sd / (0.005 * Z * Z), 1.0, 0.02);
  // Nearer than the minimum range, nothing is valid.
  for (float z : RenderDepth(WallAt(0.25), o, R_WC, Vec3::Zero(), 1).metres) ASSERT_EQ(z, 0.0f);
}

// A box 1 m ahead of a wall at 8 m: the disparity jumps by f b (1/1 − 1/8) = 4.2 px at the box's
// silhouette. Every pixel is checked against an analytic oracle: invalid exactly when it is in
// the stereo shadow (the segment from the second imager to its point enters the box) or within
// 1 px of a pixel whose disparity differs by more than 0.5 px.
TEST(SimDepthCamera, TheD435ModelHasHolesAtEdgesAndInTheStereoShadow) {
  DepthCameraOptions o = DepthSensorModel("d435").value();
  o.noise_coeff_per_m = 0.0;
  o.dropout_rate = 0.0;
  World w("box before wall");
  Box box;
  box.center = Vec3(1.25, 0.0, 0.0);
  box.half = Vec3(0.25, 0.3, 3.0);
  w.AddBox(box, 0.0, "box");
  w.AddPlane(VerticalPlane(Vec3(8.0, 0.0, 0.0), -Vec3::UnitX(), 100.0, 100.0), 0.0, "wall");
  ASSERT_TRUE(w.Build(1).ok());
  Mat3 R_WC;
  ForwardCamera(o, 0.0, &R_WC);
  const Vec3 t_WC = Vec3::Zero(), t_WR = t_WC + o.stereo_baseline_m * R_WC.col(0);
  const DepthFrame f = RenderDepth(w, o, R_WC, t_WC, 1);
  const core::Camera& cam = o.camera;
  const double fb = cam.fx * o.stereo_baseline_m;

  auto truth = [&](int u, int v) {  // analytic depth: the box's front face or the wall
    const Vec3 d = R_WC * Vec3((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
    return std::isfinite(testing::RayBoxEntry(box, t_WC, d)) ? 1.0 : 8.0;
  };
  int mismatches = 0, shadowed = 0, edges = 0;
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      const double z = truth(u, v);
      const Vec3 X = t_WC + z * (R_WC * Vec3((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0));
      const double len = (X - t_WR).norm();
      const bool shadow = std::isfinite(testing::RayBoxEntry(box, t_WR, X - t_WR, 1.0 - 0.02 / len));
      bool edge = false;
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du) {
          const int uu = u + du, vv = v + dv;
          if (uu >= 0 && vv >= 0 && uu < cam.width && vv < cam.height)
            edge = edge || std::abs(fb / z - fb / truth(uu, vv)) > 0.5;
        }
      shadowed += shadow && !edge ? 1 : 0;
      edges += edge ? 1 : 0;
      const bool expect_valid = !shadow && !edge;
      if (expect_valid != (f.at(u, v) > 0.0f)) ++mismatches;
      if (expect_valid) {
        EXPECT_NEAR(f.at(u, v), z, 1e-4 * z) << u << "," << v;
      }
    }
  std::printf("edge holes %d px, stereo shadow beyond them %d px, mismatches %d\n", edges, shadowed, mismatches);
  EXPECT_EQ(mismatches, 0);
  EXPECT_GE(edges, 2 * 2 * cam.height) << "both silhouettes, 2 px each, in every row";
  // The shadow lies on the side away from the second imager (x_C, larger u): in the middle row,
  // the invalid band left of the box is the 4.2 px jump wide, the one right of it 1 px.
  const int v = cam.height / 2;
  int first_box = -1, last_box = -1;
  for (int u = 0; u < cam.width; ++u)
    if (truth(u, v) == 1.0) {
      last_box = u;
      if (first_box < 0) first_box = u;
    }
  ASSERT_GT(first_box, 10);
  ASSERT_LT(last_box, cam.width - 10);
  int left = 0, right = 0;
  for (int u = first_box - 1; u >= 0 && f.at(u, v) == 0.0f; --u) ++left;
  for (int u = last_box + 1; u < cam.width && f.at(u, v) == 0.0f; ++u) ++right;
  EXPECT_EQ(f.at(first_box, v), 0.0f);
  EXPECT_EQ(f.at(last_box, v), 0.0f);
  EXPECT_GT(f.at(first_box + 2, v), 0.0f);
  EXPECT_EQ(right, 1);
  EXPECT_GE(left, 4);
  EXPECT_LE(left, 5);
}

}  // namespace
}  // namespace paplan::sim
