// Tests of tools/sim/world.cc: analytic distances, landmark sampling and the Embree mesh.
#include "sim/world.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "sim/random.h"

namespace paplan::sim {
namespace {

// Brute force: the nearest of a dense grid of points on (and inside) the primitive's solid.
double BruteForceDistance(const Primitive& p, const Vec3& q, int n) {
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j)
      for (int k = 0; k <= n; ++k) {
        const double a = static_cast<double>(i) / n, b = static_cast<double>(j) / n, c = static_cast<double>(k) / n;
        Vec3 x = Vec3::Zero();
        switch (p.kind) {
          case PrimitiveKind::kBox:
            x = p.box.center + Vec3(2 * a - 1, 2 * b - 1, 2 * c - 1).cwiseProduct(p.box.half);
            break;
          case PrimitiveKind::kCylinder:
            x = p.cylinder.base + Vec3(a * p.cylinder.radius * std::cos(2 * M_PI * b),
                                       a * p.cylinder.radius * std::sin(2 * M_PI * b), c * p.cylinder.height);
            break;
          case PrimitiveKind::kPlane:
            x = p.plane.center + (2 * a - 1) * p.plane.u + (2 * b - 1) * p.plane.v;
            break;
        }
        best = std::min(best, (x - q).norm());
      }
  return best;
}

World ThreePrimitives() {
  World w("three");
  Box b;
  b.center = Vec3(2.0, 0.5, 1.0);
  b.half = Vec3(0.3, 0.6, 1.0);
  w.AddBox(b, 20.0, "box");
  Cylinder c;
  c.base = Vec3(-1.0, 2.0, 0.0);
  c.radius = 0.25;
  c.height = 3.0;
  w.AddCylinder(c, 15.0, "tree");
  w.AddPlane(VerticalPlane(Vec3(0.0, -3.0, 1.5), Vec3::UnitY(), 2.0, 1.5), 5.0, "wall");
  return w;
}

TEST(SimWorld, AnalyticDistanceMatchesBruteForceForEachPrimitive) {
  World w = ThreePrimitives();
  Rng rng(7);
  for (const Primitive& p : w.primitives()) {
    for (int trial = 0; trial < 40; ++trial) {
      const Vec3 q(Uniform(rng, -3.0, 4.0), Uniform(rng, -5.0, 4.0), Uniform(rng, -1.0, 4.0));
      const int n = 24;
      const double brute = BruteForceDistance(p, q, n);
      // The grid is at most a grid cell's half-diagonal from the true closest point.
      const double cell = p.kind == PrimitiveKind::kCylinder ? 2 * M_PI * p.cylinder.radius / n + p.cylinder.height / n
                                                             : 2.0 * 2.0 / n;
      EXPECT_LE(p.Distance(q), brute + 1e-12) << p.label << " q=" << q.transpose();
      EXPECT_GE(p.Distance(q), brute - cell) << p.label << " q=" << q.transpose();
    }
  }
}

TEST(SimWorld, DistanceIsZeroInsideASolidAndExactOnTheAxes) {
  World w = ThreePrimitives();
  const Primitive& box = w.primitives()[0];
  EXPECT_EQ(box.Distance(Vec3(2.0, 0.5, 1.0)), 0.0);
  EXPECT_NEAR(box.Distance(Vec3(2.3 + 0.7, 0.5, 1.0)), 0.7, 1e-12);
  EXPECT_NEAR(box.Distance(Vec3(2.3 + 0.3, 1.1 + 0.4, 2.0)), 0.5, 1e-12);  // off an edge: a 3-4-5 triangle
  const Primitive& tree = w.primitives()[1];
  EXPECT_NEAR(tree.Distance(Vec3(-1.0 + 1.25, 2.0, 1.0)), 1.0, 1e-12);
  EXPECT_NEAR(tree.Distance(Vec3(-1.0, 2.0, 3.5)), 0.5, 1e-12);
  const Primitive& wall = w.primitives()[2];
  EXPECT_NEAR(wall.Distance(Vec3(0.5, -1.0, 1.0)), 2.0, 1e-12);
  EXPECT_NEAR(wall.Distance(Vec3(0.0, -3.0, 1.5)), 0.0, 1e-12);
  EXPECT_NEAR(w.Distance(Vec3(2.0, 0.5, 3.0)), 1.0, 1e-12);  // above the box
}

TEST(SimWorld, LandmarksLieOnTheirSurfacesAtTheRequestedDensityFacingOut) {
  World w = ThreePrimitives();
  ASSERT_TRUE(w.Build(3).ok());
  std::vector<int> count(w.primitives().size(), 0);
  for (const Landmark& l : w.landmarks()) {
    const Primitive& p = w.primitives()[static_cast<std::size_t>(l.primitive)];
    ++count[static_cast<std::size_t>(l.primitive)];
    EXPECT_LT(p.Distance(l.position), 1e-9) << p.label;
    EXPECT_NEAR(l.normal.norm(), 1.0, 1e-12);
    // A step along the normal leaves the solid by that step.
    EXPECT_NEAR(p.Distance(l.position + 1e-3 * l.normal), 1e-3, 1e-9) << p.label;
    EXPECT_GT(l.normal.z(), -0.5) << "no landmark on a face turned to the floor";
  }
  for (std::size_t i = 0; i < w.primitives().size(); ++i) {
    const Primitive& p = w.primitives()[i];
    EXPECT_EQ(count[i], std::llround(p.feature_density * p.SurfaceArea())) << p.label;
  }
  // Box 0.6 × 1.2 × 2.0 m: the ±y sides, the ±x sides and the top.
  EXPECT_NEAR(w.primitives()[0].SurfaceArea(), 2 * 0.6 * 2.0 + 2 * 1.2 * 2.0 + 0.6 * 1.2, 1e-12);
}

TEST(SimWorld, SameSeedGivesTheSameLandmarksAndAnotherSeedOthers) {
  World a = ThreePrimitives(), b = ThreePrimitives(), c = ThreePrimitives();
  ASSERT_TRUE(a.Build(11).ok());
  ASSERT_TRUE(b.Build(11).ok());
  ASSERT_TRUE(c.Build(12).ok());
  ASSERT_EQ(a.landmarks().size(), b.landmarks().size());
  for (std::size_t i = 0; i < a.landmarks().size(); ++i)
    EXPECT_EQ(a.landmarks()[i].position, b.landmarks()[i].position);
  EXPECT_NE(a.landmarks()[0].position, c.landmarks()[0].position);
}

TEST(SimWorld, EmbreeRayHitsLieOnTheAnalyticSurfacesAndOcclusionSeesThem) {
  World w = ThreePrimitives();
  ASSERT_TRUE(w.Build(1).ok());
  Rng rng(5);
  int hits = 0;
  double worst = 0.0;
  for (int i = 0; i < 2000; ++i) {
    const Vec3 o(Uniform(rng, -0.5, 0.5), Uniform(rng, -0.5, 0.5), Uniform(rng, 0.5, 2.5));
    const Vec3 target = w.landmarks()[static_cast<std::size_t>(rng() % w.landmarks().size())].position;
    const Vec3 d = target - o;
    double t;
    if (!w.Intersect(o, d, &t)) continue;
    ++hits;
    const Vec3 p = o + t * d;
    worst = std::max(worst, w.Distance(p));
  }
  // Every ray aims at a point on a surface, so it hits something (that point or an occluder);
  // only a ray that grazes a trunk may slip past its inscribed prism.
  EXPECT_GE(hits, 1980);
  // Boxes and planes are exact; the 32-gon trunk lies within r(1 − cos(π/32)) = 1.2 mm of the circle.
  EXPECT_LT(worst, 0.25 * (1.0 - std::cos(M_PI / kCylinderSegments)) + 1e-4);
  std::printf("max distance of a hit from the analytic surface: %.2e m\n", worst);
  // Through the middle of the box: occluded; beside it: not.
  EXPECT_TRUE(w.Occluded(Vec3(0.0, 0.5, 1.0), Vec3(4.0, 0.5, 1.0), 0.01));
  EXPECT_FALSE(w.Occluded(Vec3(0.0, 0.5, 2.5), Vec3(4.0, 0.5, 2.5), 0.01));
  // A landmark on the near face is not occluded by its own face thanks to the margin.
  EXPECT_FALSE(w.Occluded(Vec3(0.0, 0.5, 1.0), Vec3(1.7, 0.5, 1.0), 0.01));
}

TEST(SimWorld, BuildRejectsADegeneratePrimitiveNamingIt) {
  World w("bad");
  Box b;
  b.half = Vec3(0.5, 0.0, 0.5);
  w.AddBox(b, 1.0, "flat box");
  const Status s = w.Build(1);
  EXPECT_EQ(s.code(), core::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("flat box"), std::string::npos) << s.message();
  EXPECT_EQ(World("empty").Build(1).code(), core::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace paplan::sim
