// Pyramid (core/pyramid.h): containment, face functions and the exact distance, against
// independent oracles (projection to pixels, dense sampling of the solid).
#include "paplan/core/pyramid.h"

#include <gtest/gtest.h>

#include <random>

#include "testing/depth_scenes.h"

namespace paplan::core {
namespace {

constexpr double kF = 100.0, kC = 80.0;

Pyramid MakePyramid(int x0, int x1, int y0, int y1, double base) {
  Camera cam;
  cam.fx = cam.fy = kF;
  cam.cx = cam.cy = kC;
  return testing::MakePyramid(cam, x0, x1, y0, y1, base);
}

// The pixel-space definition: inside when u, v lie within the pixel edges and Z ≤ base.
bool InsideByPixels(const Pyramid& P, const Vec3& p, double inset) {
  if (!(p.z() > 0.0) || p.z() > P.base) return false;
  const double u = kF * p.x() / p.z() + kC, v = kF * p.y() / p.z() + kC;
  return u >= P.x0 - 0.5 + inset && u <= P.x1 + 0.5 - inset && v >= P.y0 - 0.5 + inset && v <= P.y1 + 0.5 - inset;
}

TEST(Pyramid, ContainsAgreesWithThePixelRectangleAndTheBase) {
  const Pyramid P = MakePyramid(60, 100, 70, 90, 3.0);
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> ux(-1.0, 1.0), uz(0.05, 4.0);
  for (int i = 0; i < 20000; ++i) {
    const Vec3 p(ux(rng), ux(rng), uz(rng));
    EXPECT_EQ(P.Contains(p), InsideByPixels(P, p, 0.0)) << p.transpose();
    EXPECT_EQ(P.ContainsWithBuffer(p), InsideByPixels(P, p, 1.0)) << p.transpose();
    bool faces = true;
    for (int k = 0; k < 4; ++k) {
      faces = faces && P.Face(k, p) >= 0.0;
      EXPECT_NEAR(P.Face(k, p), P.FaceNormal(k).dot(p), 1e-12);
    }
    EXPECT_EQ(P.Contains(p), faces && p.z() <= P.base);
  }
}

TEST(Pyramid, DistanceMatchesDenseSamplingOfTheSolid) {
  const Pyramid P = MakePyramid(50, 110, 60, 85, 2.5);
  // Dense samples of the closed pyramid's surface, where the nearest point of an outside query
  // lies: the four lateral triangles (apex, corner i, corner i+1) and the base rectangle.
  const double B = P.base;
  const Vec3 c[4] = {{P.left * B, P.top * B, B}, {P.right * B, P.top * B, B}, {P.right * B, P.bottom * B, B},
                     {P.left * B, P.bottom * B, B}};
  std::vector<Vec3> surface;
  const int n = 150;
  for (int i = 0; i <= n; ++i) {
    for (int j = 0; j <= n; ++j) {
      const double a = static_cast<double>(i) / n, b = static_cast<double>(j) / n;
      for (int k = 0; k < 4; ++k) surface.push_back(a * (c[k] + b * (c[(k + 1) % 4] - c[k])));
      surface.push_back(c[0] + a * (c[1] - c[0]) + b * (c[3] - c[0]));
    }
  }
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> ux(-1.5, 1.5), uz(-0.5, 4.0);
  double worst = 0.0;
  for (int i = 0; i < 300; ++i) {
    const Vec3 q(ux(rng), ux(rng), uz(rng));
    const double d = P.Distance(q);
    if (P.Contains(q)) {
      EXPECT_EQ(d, 0.0);
      continue;
    }
    double best = 1e300;
    for (const Vec3& s : surface) best = std::min(best, (q - s).norm());
    // The grid spacing bounds how far the sampled minimum can sit above the true one.
    EXPECT_LE(d, best + 1e-12) << q.transpose();
    EXPECT_GE(d, best - 0.02) << q.transpose();
    worst = std::max(worst, best - d);
  }
  std::printf("pyramid distance vs sampling: largest gap %.4f m (grid spacing <= 0.02 m)\n", worst);
}

TEST(Pyramid, DistanceOfAPointBesideAFaceIsItsPlaneDistance) {
  const Pyramid P = MakePyramid(70, 90, 70, 90, 10.0);
  // A point to the right of the right face, level with the rectangle's middle row.
  const Vec3 on_face(P.right * 3.0, 0.0, 3.0);
  const Vec3 n = P.FaceNormal(1).normalized();
  const Vec3 q = on_face - 0.3 * n;  // 0.3 m outside along the (inward) normal
  EXPECT_NEAR(P.Distance(q), 0.3, 1e-9);
  EXPECT_NEAR(-P.Face(1, q) / P.FaceNormal(1).norm(), 0.3, 1e-9);
}

}  // namespace
}  // namespace paplan::core
