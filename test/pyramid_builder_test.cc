// PyramidBuilder (core/pyramid_builder.h): the SPEC §5 pyramid rules on hand-built and random
// depth images, each checked against an independent oracle (brute-force distances from every
// depth pixel, the wall geometry sampled point by point).
#include "paplan/core/pyramid_builder.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

#include "testing/depth_scenes.h"
#include "testing/rappids_scenes.h"

namespace paplan::core {
namespace {

using testing::RappidsCamera;
using testing::SceneFromFunction;

DepthImage Scene(const Camera& cam, const std::function<float(int, int)>& depth,
                 InvalidDepthPolicy policy = InvalidDepthPolicy::kMaxRange) {
  return SceneFromFunction(cam, depth, policy);
}

PyramidParams Params(double r = 0.46, double l = 1.0) {
  PyramidParams p;
  p.radius = r;
  p.min_check_depth = l;
  return p;
}

// The SPEC §5 invariant, by brute force over every pixel: each depth point is at least r from
// the pyramid unless it is r beyond its base; every pixel inside is at least base + r deep; the
// query is inside the buffered faces and not below the base.
void ExpectValid(const PyramidBuilder& b, const DepthImage& depth, const Pyramid& P, const Vec3& query) {
  const Camera& cam = b.camera();
  const double r = b.params().radius;
  EXPECT_TRUE(P.ContainsWithBuffer(query)) << query.transpose();
  EXPECT_GE(P.base, query.z());
  EXPECT_GE(P.x0, b.window_x0());
  EXPECT_LE(P.x1, b.window_x1());
  EXPECT_GE(P.y0, b.window_y0());
  EXPECT_LE(P.y1, b.window_y1());
  for (int v = 0; v < depth.height(); ++v) {
    for (int u = 0; u < depth.width(); ++u) {
      const double d = depth.at(u, v);
      if (!std::isfinite(d)) continue;
      const bool inside = u >= P.x0 && u <= P.x1 && v >= P.y0 && v <= P.y1;
      if (inside) {
        EXPECT_GE(d, P.base + r - 1e-6) << "pixel " << u << "," << v << " inside is too shallow";
        continue;
      }
      if (d >= P.base + r) continue;
      EXPECT_GE(P.Distance(cam.Deproject(u, v, d)), r * (1.0 - 1e-9))
          << "pixel " << u << "," << v << " at " << d << " m is closer than r to [" << P.x0 << "," << P.x1 << "]x["
          << P.y0 << "," << P.y1 << "] base " << P.base;
    }
  }
}

TEST(PyramidBuilder, WindowKeepsEveryFaceRFromTheOccupiedSpaceOutsideTheView) {
  for (double r : {0.1, 0.26, 0.46}) {
    const Camera cam = RappidsCamera();
    const double l = 1.0;
    const PyramidBuilder b(Scene(cam, [](int, int) { return 20.0f; }), cam, Params(r, l));
    ASSERT_FALSE(b.window_empty());
    // Oracle: the distance from sampled points of the occupied region beyond the left wall
    // (u ≤ −½, Z ≥ l) to the half-space inside a left face through the pixel edge x0 − ½.
    auto left_clearance = [&](int x0) {
      const Vec3 n = Vec3(cam.fx, 0.0, -(x0 - 0.5 - cam.cx)).normalized();
      double best = 1e300;
      for (double z = l; z <= 20.0; z += 0.01)
        for (double du = 0.0; du <= 30.0; du += 0.5) best = std::min(best, -n.dot(cam.Deproject(-0.5 - du, 60.0, z)));
      return best;
    };
    auto top_clearance = [&](int y0) {
      const Vec3 n = Vec3(0.0, cam.fy, -(y0 - 0.5 - cam.cy)).normalized();
      double best = 1e300;
      for (double z = l; z <= 20.0; z += 0.01)
        for (double dv = 0.0; dv <= 30.0; dv += 0.5) best = std::min(best, -n.dot(cam.Deproject(80.0, -0.5 - dv, z)));
      return best;
    };
    auto right_clearance = [&](int x1) {
      const Vec3 n = Vec3(-cam.fx, 0.0, x1 + 0.5 - cam.cx).normalized();
      double best = 1e300;
      for (double z = l; z <= 20.0; z += 0.01)
        for (double du = 0.0; du <= 30.0; du += 0.5)
          best = std::min(best, -n.dot(cam.Deproject(cam.width - 0.5 + du, 60.0, z)));
      return best;
    };
    auto bottom_clearance = [&](int y1) {
      const Vec3 n = Vec3(0.0, -cam.fy, y1 + 0.5 - cam.cy).normalized();
      double best = 1e300;
      for (double z = l; z <= 20.0; z += 0.01)
        for (double dv = 0.0; dv <= 30.0; dv += 0.5)
          best = std::min(best, -n.dot(cam.Deproject(80.0, cam.height - 0.5 + dv, z)));
      return best;
    };
    // Each bound of the window clears r; one pixel further out does not.
    EXPECT_GE(left_clearance(b.window_x0()), r - 1e-9);
    EXPECT_LT(left_clearance(b.window_x0() - 1), r);
    EXPECT_GE(right_clearance(b.window_x1()), r - 1e-9);
    EXPECT_LT(right_clearance(b.window_x1() + 1), r);
    EXPECT_GE(top_clearance(b.window_y0()), r - 1e-9);
    EXPECT_LT(top_clearance(b.window_y0() - 1), r);
    EXPECT_GE(bottom_clearance(b.window_y1()), r - 1e-9);
    EXPECT_LT(bottom_clearance(b.window_y1() + 1), r);
    std::printf("r = %.2f m: window x [%d, %d], y [%d, %d]\n", r, b.window_x0(), b.window_x1(), b.window_y0(),
                b.window_y1());
  }
}

TEST(PyramidBuilder, WindowIsEmptyWhenTheViewIsNarrowerThanTheVehicle) {
  // 640×480 at f = 585 (the real RGB-D frames): ±0.41 m of view at 1 m, less than r = 0.46 m.
  Camera cam;
  cam.fx = cam.fy = 585.0;
  cam.R_BC = Mat3::Identity();
  const PyramidBuilder b(Scene(cam, [](int, int) { return 20.0f; }), cam, Params(0.46, 1.0));
  EXPECT_TRUE(b.window_empty());
  Pyramid P;
  EXPECT_FALSE(b.Build(Vec3(0.0, 0.0, 2.0), &P));
  EXPECT_FALSE(b.MayContain(Vec3(0.0, 0.0, 2.0)));
}

TEST(PyramidBuilder, FreeSpaceGivesTheWholeWindowWithTheBaseRBeforeTheBackground) {
  const Camera cam = RappidsCamera();
  const DepthImage depth = Scene(cam, [](int, int) { return 0.0f; });  // no returns: max_range, 20 m
  const PyramidBuilder b(depth, cam, Params());
  Pyramid P;
  const Vec3 q = cam.Deproject(80.0, 60.0, 2.0);
  ASSERT_TRUE(b.Build(q, &P));
  EXPECT_EQ(P.x0, b.window_x0());
  EXPECT_EQ(P.x1, b.window_x1());
  EXPECT_EQ(P.y0, b.window_y0());
  EXPECT_EQ(P.y1, b.window_y1());
  EXPECT_NEAR(P.base, 20.0 - 0.46, 1e-6);
  ExpectValid(b, depth, P, q);
}

TEST(PyramidBuilder, WallAheadLimitsTheBaseAndBlocksQueriesWithinRadius) {
  const Camera cam = RappidsCamera();
  const DepthImage depth = Scene(cam, [](int, int) { return 3.0f; });
  const PyramidBuilder b(depth, cam, Params());
  Pyramid P;
  const Vec3 q = cam.Deproject(80.0, 60.0, 2.0);
  ASSERT_TRUE(b.Build(q, &P));
  EXPECT_NEAR(P.base, 3.0 - 0.46, 1e-6);
  ExpectValid(b, depth, P, q);
  EXPECT_FALSE(b.Build(cam.Deproject(80.0, 60.0, 2.6), &P));  // 2.6 + 0.46 > 3
  EXPECT_FALSE(b.MayContain(cam.Deproject(80.0, 60.0, 2.6)));
}

TEST(PyramidBuilder, PoleIsKeptRAwayFromTheFaces) {
  const Camera cam = RappidsCamera();
  // A pole 0.2 m wide at 2 m in front of a far background.
  const DepthImage depth = Scene(cam, [](int u, int) { return (u >= 75 && u <= 85) ? 2.0f : 0.0f; });
  const PyramidBuilder b(depth, cam, Params());
  Pyramid P;
  // Beyond the pole's depth, the query behind it is impossible, one beside it is not.
  EXPECT_FALSE(b.Build(cam.Deproject(80.0, 60.0, 2.5), &P));
  const Vec3 beside = cam.Deproject(110.0, 60.0, 2.5);
  ASSERT_TRUE(b.Build(beside, &P));
  ExpectValid(b, depth, P, beside);
  // The pole's right edge (u = 85 at 2 m) stays at least r from the left face.
  EXPECT_GE(P.x0 - 0.5 - 85.0, 0.46 * cam.fx / 2.0 * 0.99);
  // In front of the pole the pyramid may cover it, with its base r before it.
  const Vec3 front = cam.Deproject(80.0, 60.0, 1.2);
  ASSERT_TRUE(b.Build(front, &P));
  ExpectValid(b, depth, P, front);
  EXPECT_LE(P.base, 2.0 - 0.46 + 1e-9);
}

TEST(PyramidBuilder, SecondAttemptWithTheShallowestBaseClearsAnObstacleBelowIt) {
  const Camera cam = RappidsCamera();
  // A box at 2.4 m just below the window (rows 76–85; the window ends at row 74). Under RAPPIDS's
  // base d_min − r = 19.54 m it would have to be r beside the bottom face, which the query row
  // cannot afford; under the shallowest base, the query depth 1.9 m, it is r beyond the base.
  const DepthImage depth =
      Scene(cam, [](int u, int v) { return (v >= 76 && v <= 85 && u >= 60 && u <= 100) ? 2.4f : 0.0f; });
  const PyramidBuilder b(depth, cam, Params());
  ASSERT_EQ(b.window_y1(), 74);
  Pyramid P;
  const Vec3 q = cam.Deproject(80.0, 66.0, 1.9);
  ASSERT_TRUE(b.Build(q, &P));
  ExpectValid(b, depth, P, q);
  EXPECT_NEAR(P.base, 1.9, 1e-9);
  EXPECT_EQ(P.y1, b.window_y1());
}

TEST(PyramidBuilder, EachInvalidDepthPolicyIsHonoured) {
  const Camera cam = RappidsCamera();
  // A wall at 6 m with a hole of invalid pixels in the middle.
  auto raw = [](int u, int v) { return (u >= 70 && u <= 90 && v >= 50 && v <= 70) ? 0.0f : 6.0f; };
  const Vec3 q = cam.Deproject(80.0, 60.0, 2.0);
  Pyramid P;
  {
    const DepthImage d = Scene(cam, raw, InvalidDepthPolicy::kOccupied);  // hole = obstacle at 0.5 m
    const PyramidBuilder b(d, cam, Params());
    EXPECT_FALSE(b.Build(q, &P));
    EXPECT_FALSE(b.MayContain(q));
  }
  {
    const DepthImage d = Scene(cam, raw, InvalidDepthPolicy::kMaxRange);  // hole = 20 m
    const PyramidBuilder b(d, cam, Params());
    ASSERT_TRUE(b.Build(q, &P));
    ExpectValid(b, d, P, q);
    EXPECT_NEAR(P.base, 6.0 - 0.46, 1e-6);
  }
  {
    const DepthImage d = Scene(cam, raw, InvalidDepthPolicy::kFree);  // hole = +inf, no obstacle
    const PyramidBuilder b(d, cam, Params());
    ASSERT_TRUE(b.Build(q, &P));
    ExpectValid(b, d, P, q);
    // Through the hole the free policy lets a pyramid reach past the wall.
    EXPECT_TRUE(b.Build(cam.Deproject(80.0, 60.0, 8.0), &P));
    ExpectValid(b, d, P, cam.Deproject(80.0, 60.0, 8.0));
  }
}

TEST(PyramidBuilder, AllPixelsInvalidFollowThePolicy) {
  const Camera cam = RappidsCamera();
  const Vec3 q = cam.Deproject(80.0, 60.0, 2.0);
  Pyramid P;
  const DepthImage occupied = Scene(cam, [](int, int) { return 0.0f; }, InvalidDepthPolicy::kOccupied);
  EXPECT_FALSE(PyramidBuilder(occupied, cam, Params()).Build(q, &P));
  const DepthImage free = Scene(cam, [](int, int) { return 0.0f; }, InvalidDepthPolicy::kFree);
  const PyramidBuilder b(free, cam, Params());
  ASSERT_TRUE(b.Build(q, &P));
  EXPECT_TRUE(std::isinf(P.base));
  EXPECT_EQ(P.x0, b.window_x0());
  EXPECT_EQ(P.y1, b.window_y1());
}

TEST(PyramidBuilder, EveryPyramidOnRandomScenesKeepsItsSeedAndTheRadius) {
  // The invariant on random RAPPIDS scenes, several radii, and random extra boxes; a face move
  // written to the wrong face (RAPPIDS's rightEdgeShrunk = bottomShrinkTemp) would break it.
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  int built = 0, failed = 0;
  for (double r : {0.1, 0.26, 0.46}) {
    testing::RappidsSceneGenerator gen(static_cast<std::uint64_t>(r * 100));
    for (int s = 0; s < 60; ++s) {
      testing::RappidsScene scene = gen.Next();
      // Up to three boxes at random depths, painted over the bars.
      const int boxes = static_cast<int>(u01(rng) * 4);
      for (int k = 0; k < boxes; ++k) {
        const int x0 = static_cast<int>(u01(rng) * 150), y0 = static_cast<int>(u01(rng) * 110);
        const int w = 2 + static_cast<int>(u01(rng) * 20), h = 2 + static_cast<int>(u01(rng) * 20);
        const auto mm = static_cast<std::uint16_t>(800 + u01(rng) * 3000);
        for (int v = y0; v < std::min(120, y0 + h); ++v)
          for (int u = x0; u < std::min(160, x0 + w); ++u) scene.raw[static_cast<std::size_t>(v) * 160 + u] = mm;
      }
      const DepthImage depth = scene.Depth(testing::RappidsPolicy());
      const PyramidBuilder b(depth, scene.camera, Params(r, 1.0));
      for (int q = 0; q < 8; ++q) {
        const Vec3 p = scene.camera.Deproject(b.window_x0() + u01(rng) * (b.window_x1() - b.window_x0()),
                                              b.window_y0() + u01(rng) * (b.window_y1() - b.window_y0()),
                                              1.0 + 2.5 * u01(rng));
        Pyramid P;
        const bool ok = b.Build(p, &P);
        if (!b.MayContain(p)) {
          EXPECT_FALSE(ok);
        }
        if (!ok) {
          ++failed;
          continue;
        }
        ++built;
        ExpectValid(b, depth, P, p);
        if (::testing::Test::HasFailure()) {
          ADD_FAILURE() << "r " << r << " scene " << s << " query " << p.transpose();
          return;
        }
      }
    }
  }
  std::printf("random scenes: %d pyramids built, %d queries impossible\n", built, failed);
  EXPECT_GT(built, 300);
}

}  // namespace
}  // namespace paplan::core
