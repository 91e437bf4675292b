// Tests of scheduler/frame_collision.cc: the collision stage of one depth frame (its image check,
// its mode, the verifier's capped and full meshes, the brute-force obstacle test). The blind
// zone on the frame memory is tested in frame_memory_test.cc, against the simulator's exact
// worlds (FrameCollisionStage.BlindZoneIsCheckedOnTheFramesSeenOnTheWay).
#include "paplan/scheduler/frame_collision.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "testing/depth_scenes.h"

namespace paplan::scheduler {
namespace {

TEST(FrameCollisionStage, ChecksTheImageAgainstTheCameraAndTakesTheModeFromTheConfig) {
  const core::Camera cam = testing::RappidsPlanningCamera();
  core::VehicleState at_origin;
  core::PlannerConfig cfg;
  core::Camera wrong = cam;
  wrong.width = cam.width / 2;
  const core::DepthImage wall = testing::SceneFromFunction(cam, [](int, int) { return 7.0f; });
  const auto bad = FrameCollisionStage::Create(wall, wrong, at_origin, cfg);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().message().rfind("camera.width/height: 80x120 does not match the depth image 160x120", 0), 0u)
      << bad.status().message();
  const auto empty = FrameCollisionStage::Create(core::DepthImage(), cam, at_origin, cfg);
  ASSERT_FALSE(empty.ok());
  EXPECT_EQ(empty.status().message(), "depth: the image is empty");
  // Deterministic mode publishes pyramids between batches (verdicts do not depend on the
  // threads); budget mode at once.
  cfg.candidates = 100;
  EXPECT_TRUE(FrameCollisionStage::Create(wall, cam, at_origin, cfg).value()->DeterministicInParallel());
  cfg.candidates = 0;
  cfg.budget_ms = 60.0;
  EXPECT_FALSE(FrameCollisionStage::Create(wall, cam, at_origin, cfg).value()->DeterministicInParallel());
}

// The frame's verifier mesh is capped below the candidates' reach; a chosen trajectory that
// goes deeper is verified on the full mesh instead, with the full mesh's verdict.
TEST(FrameCollisionStage, VerifiesDeepTrajectoriesOnTheFullMesh) {
  const core::Camera cam = testing::RappidsPlanningCamera();
  const core::DepthImage wall = testing::SceneFromFunction(cam, [](int, int) { return 7.0f; });
  core::VehicleState at_origin;
  core::PlannerConfig cfg;  // depth_max 4 m: the mesh is capped at 5.46 m
  auto stage = FrameCollisionStage::Create(wall, cam, at_origin, cfg).value();
  const core::Vec3 fwd = at_origin.R_WB * cam.R_BC * core::Vec3(0, 0, 1);  // the optical axis, world
  const auto shallow = core::Trajectory::MinJerk(at_origin.p, core::Vec3::Zero(), core::Vec3::Zero(), 3.5 * fwd, 2.0);
  const auto deep_free = core::Trajectory::MinJerk(at_origin.p, core::Vec3::Zero(), core::Vec3::Zero(), 6.0 * fwd, 3.0);
  const auto into_wall = core::Trajectory::MinJerk(at_origin.p, core::Vec3::Zero(), core::Vec3::Zero(), 6.8 * fwd, 3.0);
  EXPECT_TRUE(stage->Verify(shallow));
  EXPECT_EQ(stage->full_mesh_verifications(), 0);
  EXPECT_TRUE(stage->Verify(deep_free));  // 1 m from the wall at 7 m
  EXPECT_FALSE(stage->Verify(into_wall));  // 0.2 m from it
  EXPECT_EQ(stage->full_mesh_verifications(), 2);
}

// SeesObstacleAt against a brute force over every pixel: a scene of small patches at random
// depths (everything else at max range) and balls all over the view, on and off axis, near and
// far, some centred on a patch's surface. An off-axis ball's image reaches further out than a
// square of r f / (Z − r) round its centre's pixel, so the test holds only with the footprint of
// the ball's bounding box (core::Camera::BallImageBounds).
TEST(FrameCollisionStage, SeesAnObstacleInABallExactlyWhenSomePixelIsInsideIt) {
  const core::Camera cam;  // 640×480, f = 386
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::vector<float> metres(static_cast<std::size_t>(cam.width) * cam.height, 0.0f);
  for (int k = 0; k < 40; ++k) {
    const int u = static_cast<int>(u01(rng) * cam.width), v = static_cast<int>(u01(rng) * cam.height);
    const float d = static_cast<float>(0.8 + 5.0 * u01(rng));
    for (int dv = 0; dv < 6; ++dv)
      for (int du = 0; du < 6; ++du)
        if (u + du < cam.width && v + dv < cam.height)
          metres[static_cast<std::size_t>(v + dv) * cam.width + u + du] = d;
  }
  core::DepthPolicy policy;
  policy.invalid = core::InvalidDepthPolicy::kFree;
  const core::DepthImage depth = core::DepthImage::FromMetres(cam.width, cam.height, metres, policy);
  core::VehicleState at_origin;
  core::PlannerConfig cfg;
  cfg.depth = policy;
  auto stage = FrameCollisionStage::Create(depth, cam, at_origin, cfg).value();
  const double r = 0.46;
  int seen = 0, off_axis_seen = 0;
  for (int q = 0; q < 3000; ++q) {
    core::Vec3 p_C;
    if (q % 2 == 0) {  // anywhere in and round the view
      p_C = cam.Deproject(u01(rng) * 1.3 * cam.width - 0.15 * cam.width, u01(rng) * cam.height, 0.6 + 6.0 * u01(rng));
    } else {  // next to a measured point
      int i;
      do i = static_cast<int>(u01(rng) * metres.size()); while (metres[static_cast<std::size_t>(i)] == 0.0f);
      p_C = cam.Deproject(i % cam.width, i / cam.width, metres[static_cast<std::size_t>(i)]) +
            core::Vec3(0.8 * (u01(rng) - 0.5), 0.8 * (u01(rng) - 0.5), 0.8 * (u01(rng) - 0.5));
    }
    if (!(p_C.z() > r)) continue;
    bool brute = false;
    for (int v = 0; v < cam.height && !brute; ++v)
      for (int u = 0; u < cam.width && !brute; ++u) {
        const float d = depth.at(u, v);
        brute = std::isfinite(d) && d > 0.0f && (cam.Deproject(u, v, d) - p_C).norm() < r;
      }
    const core::Vec3 p_W = stage->R_WC() * p_C + stage->t_WC();
    ASSERT_EQ(stage->SeesObstacleAt(p_W, r), brute) << "ball at " << p_C.transpose();
    seen += brute;
    off_axis_seen += brute && std::fabs(p_C.x() / p_C.z()) > 0.5;
  }
  std::printf("balls that hold a measured point: %d, %d of them off axis\n", seen, off_axis_seen);
  EXPECT_GT(off_axis_seen, 20);

  // The case that needs the bounding box: a ball at (1.8, 0, 3) m, r = 0.46 m, and one measured
  // point 0.453 m from its centre near its outer tangent, at pixel (626, 240): 3.4 px beyond a
  // square of r f / (Z − r) + 1 px round the centre's pixel.
  std::vector<float> one(static_cast<std::size_t>(cam.width) * cam.height, 0.0f);
  one[240 * static_cast<std::size_t>(cam.width) + 626] = 2.718f;
  const core::DepthImage lone = core::DepthImage::FromMetres(cam.width, cam.height, one, policy);
  auto lone_stage = FrameCollisionStage::Create(lone, cam, at_origin, cfg).value();
  const core::Vec3 ball(1.8, 0.0, 3.0);
  ASSERT_LT((cam.Deproject(626, 240, 2.718f) - ball).norm(), r);
  EXPECT_TRUE(lone_stage->SeesObstacleAt(lone_stage->R_WC() * ball + lone_stage->t_WC(), r));
}

}  // namespace
}  // namespace paplan::scheduler
