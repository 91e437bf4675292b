// The Embree verifier (kernels/depth_mesh.h) against analytic geometry and a brute-force
// re-implementation of the mesh.
#include "paplan/kernels/depth_mesh.h"

#include <gtest/gtest.h>
#include <tbb/task_group.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cmath>
#include <functional>
#include <random>

#include "paplan/core/candidate_sampler.h"
#include "paplan/core/geometry.h"
#include "testing/depth_scenes.h"
#include "testing/rappids_scenes.h"
#include "testing/real_frames.h"

namespace paplan::kernels {
namespace {

using core::Camera;
using core::DepthImage;
using core::Vec3;

using testing::RappidsCamera;

DepthImage Scene(const Camera& cam, const std::function<float(int, int)>& depth,
                 core::InvalidDepthPolicy policy = core::InvalidDepthPolicy::kMaxRange) {
  return testing::SceneFromFunction(cam, depth, policy);
}

std::unique_ptr<DepthMesh> Mesh(const DepthImage& depth, const Camera& cam, double l = 1.0) {
  DepthMeshParams p;
  p.min_check_depth = l;
  auto m = DepthMesh::Build(depth, cam, p);
  EXPECT_TRUE(m.ok()) << m.status().message();
  return std::move(m).value();
}

TEST(DepthMesh, FlatWallGivesTheDistanceToItsPlaneAndHidesWhatIsBehind) {
  const Camera cam = RappidsCamera();
  const auto mesh = Mesh(Scene(cam, [](int, int) { return 3.0f; }), cam);
  EXPECT_EQ(mesh->mesh_triangles(), 2 * 159 * 119);
  for (double z : {2.2, 2.6, 2.9}) {  // the view's walls are farther than the wall ahead
    const Vec3 p = cam.Deproject(80.0, 60.0, z);
    EXPECT_FALSE(mesh->Occluded(p));
    EXPECT_NEAR(mesh->NearestDistance(p, 10.0), 3.0 - z, 1e-5);
    EXPECT_NEAR(mesh->Clearance(p, 0.3), std::min(0.3, 3.0 - z), 1e-5);
    EXPECT_EQ(mesh->IsFree(p, 0.3), 3.0 - z > 0.3);
  }
  const Vec3 behind = cam.Deproject(70.0, 55.0, 3.4);
  EXPECT_TRUE(mesh->Occluded(behind));
  EXPECT_FALSE(mesh->IsFree(behind, 0.3));
  EXPECT_NEAR(mesh->Clearance(behind, 0.3), -0.3, 1e-5);  // hidden: minus the capped distance
}

TEST(DepthMesh, WallsMakeTheSpaceOutsideTheViewOccupied) {
  const Camera cam = RappidsCamera();
  const auto mesh = Mesh(Scene(cam, [](int, int) { return 20.0f; }), cam, 1.0);
  // Near the left edge of the view the nearest occupied point is on the left wall: its plane
  // u = −½ is at distance Z (u + ½)/√(f² + (cx + ½)²) when the foot lies beyond depth l.
  const double n = std::sqrt(cam.fx * cam.fx + (cam.cx + 0.5) * (cam.cx + 0.5));
  for (double u : {5.0, 10.0, 20.0}) {
    const Vec3 p = cam.Deproject(u, 60.0, 3.0);
    EXPECT_NEAR(mesh->NearestDistance(p, 2.0), 3.0 * (u + 0.5) / n, 1e-5) << u;
    EXPECT_TRUE(mesh->InView(p));
  }
  const Vec3 outside = cam.Deproject(-3.0, 60.0, 3.0);
  EXPECT_FALSE(mesh->InView(outside));
  EXPECT_FALSE(mesh->IsFree(outside, 0.1));
  EXPECT_LT(mesh->Clearance(outside, 0.1), 0.0);
  // In the middle of the view nothing is near.
  EXPECT_TRUE(mesh->IsFree(cam.Deproject(80.0, 60.0, 3.0), 0.46));
}

TEST(DepthMesh, TrianglesAcrossADepthJumpCloseTheHiddenVolume) {
  const Camera cam = RappidsCamera();
  // Near surface at 1.5 m left of column 80, far surface at 6 m from column 80 on.
  const auto mesh = Mesh(Scene(cam, [](int u, int) { return u < 80 ? 1.5f : 6.0f; }), cam);
  // The triangles between pixel 79 (1.5 m) and pixel 80 (6 m) cross the ray of u = 79.7 at
  // about 3.16 m: a point behind that is hidden, one in front of it is not. A mesh cut at the
  // jump would leave both visible.
  EXPECT_TRUE(mesh->Occluded(cam.Deproject(79.7, 60.0, 4.0)));
  EXPECT_FALSE(mesh->Occluded(cam.Deproject(79.7, 60.0, 3.0)));
  EXPECT_FALSE(mesh->Occluded(cam.Deproject(85.0, 60.0, 5.0)));
}

TEST(DepthMesh, InvalidPixelsFollowThePolicy) {
  const Camera cam = RappidsCamera();
  auto raw = [](int u, int v) { return (u >= 60 && u <= 100 && v >= 40 && v <= 80) ? 0.0f : 2.0f; };
  const Vec3 through_hole = cam.Deproject(80.0, 60.0, 3.0);
  const auto free = Mesh(Scene(cam, raw, core::InvalidDepthPolicy::kFree), cam);
  EXPECT_FALSE(free->Occluded(through_hole));  // a hole in the mesh
  const auto far = Mesh(Scene(cam, raw, core::InvalidDepthPolicy::kMaxRange), cam);
  EXPECT_FALSE(far->Occluded(through_hole));  // at 20 m, behind the point
  EXPECT_TRUE(far->Occluded(cam.Deproject(80.0, 60.0, 21.0)));
  const auto occupied = Mesh(Scene(cam, raw, core::InvalidDepthPolicy::kOccupied), cam);
  EXPECT_TRUE(occupied->Occluded(through_hole));  // an obstacle at 0.5 m
  // With every pixel invalid: occupied is a wall at 0.5 m, free is empty space.
  const auto all_occupied = Mesh(Scene(cam, [](int, int) { return 0.0f; }, core::InvalidDepthPolicy::kOccupied), cam);
  EXPECT_FALSE(all_occupied->IsFree(cam.Deproject(80, 60, 2.0), 0.46));
  const auto all_free = Mesh(Scene(cam, [](int, int) { return 0.0f; }, core::InvalidDepthPolicy::kFree), cam);
  EXPECT_EQ(all_free->mesh_triangles(), 0);
  EXPECT_TRUE(all_free->IsFree(cam.Deproject(80, 60, 2.0), 0.46));
}

TEST(DepthMesh, ThreeValidPixelsOfABlockGiveOneTriangle) {
  const Camera cam = RappidsCamera();
  // One free (invalid) pixel: the four blocks around it keep one triangle each.
  const auto mesh = Mesh(Scene(cam, [](int u, int v) { return (u == 80 && v == 60) ? 0.0f : 3.0f; },
                               core::InvalidDepthPolicy::kFree),
                         cam);
  EXPECT_EQ(mesh->mesh_triangles(), 2 * 159 * 119 - 4);
}

// The mesh rebuilt here from the SPEC §5 rule, for a brute-force nearest distance.
std::vector<std::array<Vec3, 3>> BruteForceTriangles(const DepthImage& d, const Camera& cam, double l, double far) {
  std::vector<std::array<Vec3, 3>> tris;
  auto P = [&](int u, int v) { return cam.Deproject(u, v, d.at(u, v)); };
  auto ok = [&](int u, int v) { return std::isfinite(d.at(u, v)); };
  for (int v = 0; v + 1 < d.height(); ++v)
    for (int u = 0; u + 1 < d.width(); ++u) {
      const bool a = ok(u, v), b = ok(u + 1, v), c = ok(u, v + 1), e = ok(u + 1, v + 1);
      if (a && b && c) tris.push_back({P(u, v), P(u + 1, v), P(u, v + 1)});
      if (b && e && c) tris.push_back({P(u + 1, v), P(u + 1, v + 1), P(u, v + 1)});
      if (!a && b && c && e) continue;
      if (a && !b && c && e) tris.push_back({P(u, v), P(u + 1, v + 1), P(u, v + 1)});
      if (a && b && !c && e) tris.push_back({P(u, v), P(u + 1, v), P(u + 1, v + 1)});
    }
  const double us[4] = {-0.5, d.width() - 0.5, d.width() - 0.5, -0.5}, vs[4] = {-0.5, -0.5, d.height() - 0.5, d.height() - 0.5};
  for (int i = 0; i < 4; ++i) {
    const int j = (i + 1) % 4;
    const Vec3 a = cam.Deproject(us[i], vs[i], l), b = cam.Deproject(us[j], vs[j], l);
    const Vec3 c = cam.Deproject(us[j], vs[j], far), e = cam.Deproject(us[i], vs[i], far);
    tris.push_back({a, b, c});
    tris.push_back({a, c, e});
  }
  return tris;
}

TEST(DepthMesh, NearestDistanceMatchesABruteForceSearchOverTheMesh) {
  testing::RappidsSceneGenerator gen(61);
  std::mt19937_64 rng(62);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (int s = 0; s < 3; ++s) {
    testing::RappidsScene scene = gen.Next();
    // A few invalid pixels, to exercise the three-pixel blocks under the free policy.
    for (int k = 0; k < 200; ++k) scene.raw[static_cast<std::size_t>(u01(rng) * scene.raw.size())] = 0;
    core::DepthPolicy policy;
    policy.invalid = core::InvalidDepthPolicy::kFree;
    std::vector<float> metres(scene.raw.size());
    for (std::size_t i = 0; i < metres.size(); ++i)
      metres[i] = scene.raw[i] == 0 || scene.raw[i] == 0xFFFF ? (scene.raw[i] == 0 ? 0.0f : 20.0f) : scene.raw[i] * 1e-3f;
    const DepthImage depth = DepthImage::FromMetres(160, 120, metres, policy);
    const auto mesh = Mesh(depth, scene.camera);
    const auto tris = BruteForceTriangles(depth, scene.camera, 1.0, 2.0 * 20.0 + 10.0);
    for (int q = 0; q < 60; ++q) {
      const Vec3 p = scene.camera.Deproject(160.0 * u01(rng), 120.0 * u01(rng), 1.0 + 3.0 * u01(rng));
      double best = 1e300;
      for (const auto& t : tris) best = std::min(best, core::PointTriangleDistance2(p, t[0], t[1], t[2]));
      best = std::sqrt(best);
      const double r = 0.6;
      EXPECT_NEAR(mesh->NearestDistance(p, r), std::min(best, r), 2e-5) << p.transpose();
      EXPECT_EQ(mesh->AnyWithin(p, r), best < r);
    }
  }
}

// A mesh rebuilt in place (DepthMeshCache, as a planner reuses it frame after frame) answers
// exactly as a fresh build of the same image, also when the set of invalid pixels changes; an
// image of another size gets a new mesh.
TEST(DepthMesh, RebuildingInPlaceAnswersAsAFreshBuild) {
  testing::RappidsSceneGenerator gen(64);
  std::mt19937_64 rng(65);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  DepthMeshCache cache;
  DepthMeshParams params;
  const DepthMesh* first = nullptr;
  for (int s = 0; s < 4; ++s) {
    testing::RappidsScene scene = gen.Next();
    for (int k = 0; k < 100 * s; ++k) scene.raw[static_cast<std::size_t>(u01(rng) * scene.raw.size())] = 0;
    core::DepthPolicy policy;
    policy.invalid = core::InvalidDepthPolicy::kFree;
    std::vector<float> metres(scene.raw.size());
    for (std::size_t i = 0; i < metres.size(); ++i) metres[i] = scene.raw[i] == 0 ? 0.0f : scene.raw[i] * 1e-3f;
    const DepthImage depth = DepthImage::FromMetres(160, 120, metres, policy);
    auto reused = cache.Build(depth, scene.camera, params);
    ASSERT_TRUE(reused.ok()) << reused.status().message();
    if (s == 0) first = reused.value().get();
    EXPECT_EQ(reused.value().get(), first) << "frame " << s << " did not reuse the mesh";
    const auto fresh = Mesh(depth, scene.camera);
    EXPECT_EQ(reused.value()->mesh_triangles(), fresh->mesh_triangles());
    for (int q = 0; q < 200; ++q) {
      const Vec3 p = scene.camera.Deproject(160.0 * u01(rng), 120.0 * u01(rng), 1.0 + 4.0 * u01(rng));
      EXPECT_EQ(reused.value()->Occluded(p), fresh->Occluded(p));
      EXPECT_EQ(reused.value()->NearestDistance(p, 0.6), fresh->NearestDistance(p, 0.6));
    }
    cache.Give(std::move(reused).value());
  }
  const Camera big;  // 640×480: another size, so a new mesh
  const DepthImage wall = Scene(big, [](int, int) { return 3.0f; });
  auto other = cache.Build(wall, big, params);
  ASSERT_TRUE(other.ok());
  EXPECT_EQ(other.value()->mesh_triangles(), 2 * 639 * 479);
  EXPECT_NEAR(other.value()->NearestDistance(big.Deproject(320, 240, 2.0), 5.0), 1.0, 1e-5);
}

// Tiles built on first use (DepthMeshParams::tile_blocks) answer every query as the one-scene
// mesh does: the same verdicts, and distances within 1e-6 m (far below the float32 vertices'
// rounding; the traversal's shrinking sphere can settle on the other of two triangles equally
// near within it, and the tiles restart it per tile): points anywhere (off-axis, near the camera, behind it, out of view,
// near the surfaces), radii from 5 cm to 2 m, on RAPPIDS scenes with holes, at two tile sizes
// (one that does not divide the image), and again after a rebuild in place. A query near one
// surface builds only the tiles around it.
TEST(DepthMesh, TilesBuiltOnFirstUseAnswerAsTheOneSceneMesh) {
  std::mt19937_64 rng(69);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  auto U = [&](double lo, double hi) { return lo + (hi - lo) * u01(rng); };
  double worst = 0.0;
  // 640×480 with tiles of 16 and 61 blocks, and 160×120 with tiles of 3 (fine enough that a
  // footprint bound a few pixels short is caught).
  for (const int side : {16, 61, 3}) {
    SCOPED_TRACE("tile side " + std::to_string(side));
    testing::RappidsSceneSpec spec;
    if (side != 3) {
      spec.width = 640;
      spec.height = 480;
      spec.f = 386.643;
      spec.cx = 320.0;
      spec.cy = 240.0;
    }
    testing::RappidsSceneGenerator gen(68 + side, spec);
    DepthMeshParams tiled_params;
    tiled_params.tile_blocks = side;
    DepthMeshCache cache;
    for (int s = 0; s < 2; ++s) {
      testing::RappidsScene scene = gen.Next();
      for (int k = 0; k < spec.width * spec.height / 150; ++k) scene.raw[static_cast<std::size_t>(u01(rng) * scene.raw.size())] = 0;
      core::DepthPolicy policy;
      policy.invalid = core::InvalidDepthPolicy::kFree;  // holes in the mesh too
      std::vector<float> metres(scene.raw.size());
      for (std::size_t i = 0; i < metres.size(); ++i)
        metres[i] = scene.raw[i] == 0 ? 0.0f : scene.raw[i] == 0xFFFF ? 12.0f : scene.raw[i] * 1e-3f;
      const DepthImage depth = DepthImage::FromMetres(spec.width, spec.height, metres, policy);
      const auto one = Mesh(depth, scene.camera);
      auto tiled = cache.Build(depth, scene.camera, tiled_params);  // the second scene rebuilds in place
      ASSERT_TRUE(tiled.ok()) << tiled.status().message();
      const DepthMesh& t = **tiled;
      EXPECT_EQ(t.mesh_triangles(), one->mesh_triangles());
      EXPECT_EQ(t.tiles_built(), 0);
      // One query next to a bar builds the tiles around it only.
      const int bar = static_cast<int>(std::find_if(scene.raw.begin(), scene.raw.end(),
                                                    [](std::uint16_t d) { return d > 0 && d < 0xFFFF; }) -
                                       scene.raw.begin());
      const Vec3 near_bar = scene.camera.Deproject(bar % spec.width, bar / spec.width, scene.raw[bar] * 1e-3 - 0.3);
      EXPECT_EQ(t.NearestDistance(near_bar, 0.46), one->NearestDistance(near_bar, 0.46));
      EXPECT_GT(t.tiles_built(), 0);
      EXPECT_LT(t.tiles_built(), t.tiles() / 2) << "of " << t.tiles();
      for (int q = 0; q < 1500; ++q) {
        Vec3 p;
        switch (q % 4) {
          case 0: p = scene.camera.Deproject(U(-0.15, 1.15) * spec.width, U(-0.2, 1.2) * spec.height, U(0.3, 14.0)); break;  // the view and round it
          case 1: p = Vec3(U(-8, 8), U(-8, 8), U(-2, 3)); break;                                 // near and behind the camera
          case 2: {                                                                              // near a surface
            const int i = static_cast<int>(u01(rng) * scene.raw.size());
            const double d = metres[static_cast<std::size_t>(i)] > 0 ? metres[static_cast<std::size_t>(i)] : 5.0;
            p = scene.camera.Deproject(i % spec.width, i / spec.width, d + U(-0.6, 0.6)) + Vec3(U(-0.2, 0.2), U(-0.2, 0.2), 0);
            break;
          }
          default: p = Vec3(U(-30, 30), U(-30, 30), U(0.5, 20.0)); break;                         // far off-axis
        }
        const double r = q % 3 == 0 ? 0.05 : q % 3 == 1 ? 0.46 : 2.0;
        ASSERT_EQ(t.Occluded(p), one->Occluded(p)) << p.transpose();
        ASSERT_EQ(t.AnyWithin(p, r), one->AnyWithin(p, r)) << p.transpose() << " r " << r;
        ASSERT_EQ(t.IsFree(p, r), one->IsFree(p, r)) << p.transpose() << " r " << r;
        ASSERT_NEAR(t.NearestDistance(p, r), one->NearestDistance(p, r), 1e-6) << p.transpose() << " r " << r;
        ASSERT_NEAR(t.Clearance(p, r), one->Clearance(p, r), 1e-6) << p.transpose() << " r " << r;
        worst = std::max(worst, std::fabs(t.NearestDistance(p, r) - one->NearestDistance(p, r)));
      }
      cache.Give(std::move(tiled).value());
    }
  }
  std::printf("tiles vs one scene: largest distance difference %.3g m\n", worst);
}

// A mesh capped at max_depth leaves the deep triangles out and answers every query about a
// point with Z <= max_depth - r as the full mesh does (random scenes with depths up to 20 m);
// Covers() tells the trajectories that stay that shallow from those that do not.
TEST(DepthMesh, ACappedMeshAnswersAsTheFullMeshUpToItsDepth) {
  testing::RappidsSceneGenerator gen(66);
  std::mt19937_64 rng(67);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double r = 0.46, cap = 5.5;
  for (int s = 0; s < 3; ++s) {
    const testing::RappidsScene scene = gen.Next();
    std::vector<float> metres(scene.raw.size());
    for (std::size_t i = 0; i < metres.size(); ++i)
      metres[i] = scene.raw[i] == 0 || scene.raw[i] == 0xFFFF ? 20.0f : scene.raw[i] * 1e-3f;
    const DepthImage depth = DepthImage::FromMetres(160, 120, metres, core::DepthPolicy{});
    const auto full = Mesh(depth, scene.camera);
    DepthMeshParams capped_params;
    capped_params.max_depth = cap;
    const auto capped = DepthMesh::Build(depth, scene.camera, capped_params).value();
    EXPECT_LT(capped->mesh_triangles(), full->mesh_triangles());
    for (int q = 0; q < 400; ++q) {
      const Vec3 p = scene.camera.Deproject(160.0 * u01(rng), 120.0 * u01(rng), 1.0 + (cap - r - 1.0) * u01(rng));
      EXPECT_EQ(capped->Occluded(p), full->Occluded(p)) << p.transpose();
      EXPECT_EQ(capped->NearestDistance(p, r), full->NearestDistance(p, r)) << p.transpose();
      EXPECT_EQ(capped->IsFree(p, r), full->IsFree(p, r)) << p.transpose();
    }
  }
  DepthMeshParams capped_params;
  capped_params.max_depth = cap;
  const Camera cam = RappidsCamera();
  const auto capped = DepthMesh::Build(Scene(cam, [](int, int) { return 20.0f; }), cam, capped_params).value();
  const auto shallow = core::Trajectory::MinJerk(Vec3::Zero(), Vec3(0, 0, 1), Vec3::Zero(), Vec3(0, 0, 4.0), 2.0);
  const auto deep = core::Trajectory::MinJerk(Vec3::Zero(), Vec3(0, 0, 1), Vec3::Zero(), Vec3(0, 0, 5.2), 2.0);
  EXPECT_TRUE(capped->Covers(shallow, r));
  EXPECT_FALSE(capped->Covers(deep, r));
  EXPECT_TRUE(Mesh(Scene(cam, [](int, int) { return 20.0f; }), cam)->Covers(deep, r));  // uncapped
}

TEST(DepthMesh, TrajectorySamplesAreAtMostAQuarterRadiusApart) {
  const Camera cam = RappidsCamera();
  const auto mesh = Mesh(Scene(cam, [](int, int) { return 20.0f; }), cam);
  std::mt19937_64 rng(63);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 50; ++i) {
    const core::Trajectory traj =
        core::Trajectory::MinJerk(Vec3::Zero(), Vec3(u(rng), u(rng), 2.0 + 2.0 * u(rng)), Vec3::Zero(),
                                  cam.Deproject(80 + 20 * u(rng), 60 + 10 * u(rng), 3.0 + u(rng)), 2.0 + u(rng));
    double length = 0.0;  // path length at depth ≥ l, densely
    Vec3 prev = traj.Position(0.0);
    for (int k = 1; k <= 20000; ++k) {
      const Vec3 p = traj.Position(traj.duration() * k / 20000);
      if (p.z() >= 1.0 && prev.z() >= 1.0) length += (p - prev).norm();
      prev = p;
    }
    const double r = 0.46;
    const TrajectoryCheck c = mesh->CheckTrajectory(traj, r, r / 4.0);
    EXPECT_GE(c.samples, static_cast<int>(length / (r / 4.0)));
  }
}

TEST(DepthMesh, BuildingInsideACancelledTaskGroupStillCompletes) {
  const Camera cam = RappidsCamera();
  const DepthImage wall = Scene(cam, [](int, int) { return 3.0f; });
  tbb::task_group group;
  bool built = false, correct = false;
  group.run([&] {
    group.cancel();  // the caller's work is being cancelled while the frame's mesh is built
    auto m = DepthMesh::Build(wall, cam, {});
    built = m.ok();
    if (built) correct = std::fabs(m.value()->NearestDistance(cam.Deproject(80, 60, 2.0), 5.0) - 1.0) < 1e-5;
  });
  group.wait();
  EXPECT_TRUE(built);
  EXPECT_TRUE(correct);
}

TEST(DepthMesh, RejectsAnEmptyImageAndAMismatchedCamera) {
  const Camera cam = RappidsCamera();
  auto empty = DepthMesh::Build(DepthImage(), cam, {});
  ASSERT_FALSE(empty.ok());
  EXPECT_NE(empty.status().message().find("depth"), std::string::npos);
  Camera other = cam;
  other.width = 640;
  auto mismatch = DepthMesh::Build(Scene(cam, [](int, int) { return 3.0f; }), other, {});
  ASSERT_FALSE(mismatch.ok());
  EXPECT_NE(mismatch.status().message().find("camera.width"), std::string::npos);
}

TEST(DepthMesh, ToleranceIsOnePixelFootprintAndAtLeastOneCentimetre) {
  Camera cam = RappidsCamera();
  EXPECT_DOUBLE_EQ(VerificationTolerance(0.5, cam), 0.01);
  EXPECT_NEAR(VerificationTolerance(3.0, cam), 3.0 / cam.fx, 1e-15);
  cam.fy = 50.0;
  EXPECT_NEAR(VerificationTolerance(3.0, cam), 3.0 / 50.0, 1e-15);
}

// kTolerance (the safety net's mode) stops at the first sample beyond its tolerance: on the real
// kitchen frames (end points up to 6 m deep, so that some pass through the clutter), its verdict
// is kFull's on every trajectory, it samples no more than kFull, and fewer on some that fail.
TEST(DepthMesh, ToleranceModeGivesTheFullChecksVerdictAndStopsEarly) {
  const Camera cam = testing::RealFrameCamera();
  const double r = 0.4;
  int free = 0, failed = 0, stopped_early = 0;
  for (int f = testing::kFirstRealFrame; f < testing::kEndRealFrame; f += 7) {
    auto depth = testing::LoadRealDepth(f, core::DepthPolicy{});
    ASSERT_TRUE(depth.ok()) << depth.status().message();
    const std::unique_ptr<DepthMesh> mesh = Mesh(depth.value(), cam);
    core::VehicleState state;
    state.v = Vec3(0.2, -0.1, 1.0);
    core::CandidateSampler sampler(cam, state, core::SamplingRange{1.0, 6.0, 1.0, 4.0, 4.0}, 500 + f);
    for (int i = 0; i < 40; ++i) {
      const core::Trajectory traj = sampler.Build(sampler.Next());
      const TrajectoryCheck full = mesh->CheckTrajectory(traj, r, r / 4, CheckMode::kFull);
      const TrajectoryCheck tol = mesh->CheckTrajectory(traj, r, r / 4, CheckMode::kTolerance);
      ASSERT_EQ(tol.free_within_tolerance(), full.free_within_tolerance()) << "frame " << f << ", trajectory " << i;
      EXPECT_LE(tol.samples, full.samples);
      (full.free_within_tolerance() ? free : failed) += 1;
      stopped_early += tol.samples < full.samples ? 1 : 0;
    }
  }
  EXPECT_GT(free, 0);
  EXPECT_GT(failed, 0);
  EXPECT_GT(stopped_early, 0);
  std::printf("tolerance mode: %d free, %d failed (%d of them stopped early)\n", free, failed, stopped_early);
}

}  // namespace
}  // namespace paplan::kernels
