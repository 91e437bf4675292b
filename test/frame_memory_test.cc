// The frame memory (core/frame_memory.h) against the true geometry of simulated worlds: a ball
// that a remembered frame clears must keep its radius from every solid (the analytic distance
// of sim::World, which shares no code with the memory), the drift bound must grow the ball, and
// the blind zone of a frame must be checked on what earlier frames saw.
#include "paplan/core/frame_memory.h"

#include <cmath>
#include <optional>
#include <random>

#include <gtest/gtest.h>

#include "paplan/core/config.h"
#include "paplan/scheduler/frame_collision.h"
#include "paplan/scheduler/planner.h"
#include "paplan/scheduler/planner_session.h"
#include "testing/planner_scenes.h"
#include "sim/depth_camera.h"
#include "sim/world.h"

namespace paplan::core {
namespace {

// A trunk of radius 0.15 m at (3, 0.8), a wall at x = 8 and the ground, seen from the origin
// at 1.5 m looking along +x.
sim::World TrunkWorld(double trunk_x = 3.0, double trunk_y = 0.8) {
  sim::World w("trunk");
  w.AddCylinder({Vec3(trunk_x, trunk_y, 0.0), 0.15, 6.0}, 0.0, "tree");
  w.AddPlane(sim::VerticalPlane(Vec3(8.0, 0.0, 3.0), Vec3(-1.0, 0.0, 0.0), 10.0, 3.0), 0.0, "wall");
  w.AddPlane(sim::HorizontalPlane(Vec3(4.0, 0.0, 0.0), 12.0, 12.0, true), 0.0, "ground", false);
  EXPECT_TRUE(w.Build(1).ok());
  return w;
}

sim::DepthCameraOptions ExactCamera() {
  sim::DepthCameraOptions o;
  o.noise_coeff_per_m = 0.0;
  o.dropout_rate = 0.0;
  return o;
}

struct View {
  DepthImage depth;
  Mat3 R_WC;
  Vec3 t_WC;
};

// The frame the camera takes with the body at p, heading yaw (level).
View Take(const sim::World& w, const Vec3& p, double yaw) {
  const sim::DepthCameraOptions o = ExactCamera();
  const Mat3 R_WB = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
  View v;
  v.R_WC = R_WB * o.camera.R_BC;
  v.t_WC = p + R_WB * o.camera.t_BC;
  v.depth = sim::RenderDepth(w, o, v.R_WC, v.t_WC, 0).ToDepthImage({InvalidDepthPolicy::kMaxRange, 0.5, 20.0});
  return v;
}

void Remember(FrameMemory* memory, const View& v) { memory->Add(v.depth, ExactCamera().camera, v.R_WC, v.t_WC); }

// Soundness against the truth: over random balls in and beside the view, every ball a frame
// clears keeps its radius from every solid, up to the mesh's prism error and a pixel at its
// depth (SPEC §5's tolerance). And the test clears a fair share of the balls that are free.
TEST(DepthView, ClearsOnlyBallsThatKeepTheirRadiusFromEverySolid) {
  const sim::World w = TrunkWorld();
  const View v = Take(w, Vec3(0, 0, 1.5), 0.0);
  const Camera cam = ExactCamera().camera;
  const DepthView view(v.depth, cam, v.R_WC, v.t_WC, 0.0);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> ux(0.2, 9.0), uy(-4.0, 4.0), uz(0.0, 3.5), ur(0.1, 0.6);
  int cleared = 0, free_in_view = 0, cleared_free_in_view = 0;
  for (int i = 0; i < 20000; ++i) {
    const double x = ux(rng), y = uy(rng), z = uz(rng), r = ur(rng);
    const Vec3 p(x, y, z);
    const bool ok = view.BallFree(p, r);
    const double d = w.Distance(p);
    const double pixel = (p - v.t_WC).norm() / cam.fx;
    if (ok) {
      ++cleared;
      EXPECT_GE(d, r - 0.002 - pixel) << "ball at " << p.transpose() << " r " << r;
    }
    // Free by a margin and well inside the field of view, in front of the camera.
    const Vec3 p_C = v.R_WC.transpose() * (p - v.t_WC);
    const bool inside = p_C.z() > 2.0 * r && std::abs(p_C.x() / p_C.z()) < 0.45 && std::abs(p_C.y() / p_C.z()) < 0.35;
    // ... and not in the trunk's shadow (which the frame cannot see).
    const bool shadow = std::abs(std::atan2(y - 0.8, x - 3.0)) < 0.5 && x > 3.0;
    if (inside && !shadow && d > r + 0.3) {
      ++free_in_view;
      cleared_free_in_view += ok;
    }
  }
  EXPECT_GT(cleared, 500);
  EXPECT_GT(free_in_view, 200);
  EXPECT_GT(cleared_free_in_view, free_in_view / 2) << cleared_free_in_view << " of " << free_in_view;
}

TEST(DepthView, RefusesWhatLiesBesideOrBehindTheCamera) {
  const sim::World w = TrunkWorld();
  const View v = Take(w, Vec3(0, 0, 1.5), 0.0);
  const DepthView view(v.depth, ExactCamera().camera, v.R_WC, v.t_WC, 0.0);
  EXPECT_TRUE(view.BallFree(Vec3(2.0, -0.5, 1.5), 0.3));
  EXPECT_FALSE(view.BallFree(Vec3(0.2, 0.0, 1.5), 0.3));   // reaches the camera plane
  EXPECT_FALSE(view.BallFree(Vec3(-2.0, 0.0, 1.5), 0.3));  // behind
  EXPECT_FALSE(view.BallFree(Vec3(1.0, 3.0, 1.5), 0.3));   // beside, out of the view
  EXPECT_FALSE(view.BallFree(Vec3(2.9, 0.8, 1.5), 0.3));   // at the trunk
  EXPECT_FALSE(view.BallFree(Vec3(4.0, 0.8, 1.5), 0.3));   // behind the trunk: unseen
}

// The min-pool read covers the rectangle: never more than the true minimum.
TEST(DepthView, MinimumOverCoveringBlocksIsAtMostTheTrueMinimum) {
  const sim::World w = TrunkWorld();
  const View v = Take(w, Vec3(0, 0, 1.5), 0.3);
  const DepthView view(v.depth, ExactCamera().camera, v.R_WC, v.t_WC, 0.0);
  std::mt19937_64 rng(3);
  std::uniform_int_distribution<int> U(0, v.depth.width() - 1), V(0, v.depth.height() - 1);
  for (int i = 0; i < 2000; ++i) {
    int u0 = U(rng), u1 = U(rng), v0 = V(rng), v1 = V(rng);
    if (u0 > u1) std::swap(u0, u1);
    if (v0 > v1) std::swap(v0, v1);
    float truth = std::numeric_limits<float>::infinity();
    for (int y = v0; y <= v1; ++y)
      for (int x = u0; x <= u1; ++x) truth = std::min(truth, v.depth.at(x, y));
    EXPECT_LE(view.MinDepthCovering(u0, v0, u1, v1), truth);
  }
}

// The drift bound: a ball 0.1 m clear of the trunk passes on the frame that saw it while no
// path has been flown since, and fails once 10 m flown at 2 % per metre (0.2 m) grow it.
TEST(FrameMemory, GrowsRememberedBallsByTheDriftSinceTheirFrame) {
  const sim::World w = TrunkWorld();
  FrameMemoryConfig mc;
  mc.launch_clearance = 0.0;
  mc.drift_per_m = 0.02;
  FrameMemory memory(mc);
  const View a = Take(w, Vec3(0, 0, 1.5), 0.0);
  Remember(&memory, a);
  const Vec3 near_trunk(3.0, 0.8 - 0.15 - 0.3 - 0.1, 1.5);  // 0.1 m beyond r = 0.3
  EXPECT_TRUE(memory.BallFree(near_trunk, 0.3));
  // Fly 10 m away (out and back, facing away) so that the first frame is a keyframe.
  const View b = Take(w, Vec3(-5, 0, 1.5), M_PI);
  Remember(&memory, b);
  const View c = Take(w, Vec3(0, 0, 1.5), M_PI);
  Remember(&memory, c);
  EXPECT_NEAR(memory.odometer(), 10.0, 1e-9);
  EXPECT_FALSE(memory.BallFree(near_trunk, 0.3));
  EXPECT_TRUE(memory.BallFree(near_trunk, 0.3 - 0.2));  // the same ball less the drift passes
}

// Hovering adds no keyframe, so the approach's frames stay; moving adds one per
// keyframe_distance, up to `frames`.
TEST(FrameMemory, KeepsTheApproachWhileHovering) {
  const sim::World w = TrunkWorld();
  FrameMemoryConfig mc;
  mc.frames = 4;
  mc.keyframe_distance = 0.3;
  FrameMemory memory(mc);
  for (int i = 0; i < 30; ++i) {
    const View v = Take(w, Vec3(0, 0, 1.5), 0.0);
    Remember(&memory, v);
  }
  EXPECT_EQ(memory.keyframes(), 1);
  for (int i = 1; i <= 10; ++i) {
    const View v = Take(w, Vec3(0.35 * i, 0, 1.5), 0.0);
    Remember(&memory, v);
  }
  EXPECT_EQ(memory.keyframes(), 4);
  memory.Reset();
  EXPECT_EQ(memory.keyframes(), 0);
  EXPECT_FALSE(memory.has_current());
}

// Cleared balls: a ball kept at the odometer of its frame holds the vehicle's true ball at a
// point while |p − c| + radius_true + drift ≤ r; the grid answers exactly what a brute force
// over every kept ball answers (the oracle shares none of the grid's code), and the drift since
// the ball was kept shrinks what it holds.
TEST(FrameMemory, ClearedBallsHoldTheTrueBallWithinTheirMarginLessTheDrift) {
  const sim::World w = TrunkWorld();
  FrameMemoryConfig mc;
  mc.launch_clearance = 0.0;
  mc.radius_true = 0.26;
  mc.drift_per_m = 0.02;
  FrameMemory memory(mc);
  const View a = Take(w, Vec3(0, 0, 1.5), 0.0);
  Remember(&memory, a);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Vec3> centres;
  for (int i = 0; i < 300; ++i) centres.emplace_back(2.0 * u(rng), 2.0 * u(rng), 1.5 + 0.5 * u(rng));
  memory.AddCleared(centres, 0.46);
  EXPECT_EQ(memory.cleared(), 300);
  EXPECT_TRUE(memory.ClearedHolds(centres[0]));
  EXPECT_TRUE(memory.ClearedHolds(centres[0] + Vec3(0.19, 0.0, 0.0)));
  const auto brute = [&](const Vec3& p, double drift) {
    for (const Vec3& c : centres)
      if ((p - c).norm() + 0.26 + drift <= 0.46) return true;
    return false;
  };
  int held = 0;
  for (int i = 0; i < 20000; ++i) {
    const Vec3 p(2.2 * u(rng), 2.2 * u(rng), 1.5 + 0.7 * u(rng));
    const bool h = memory.ClearedHolds(p);
    ASSERT_EQ(h, brute(p, 0.0)) << p.transpose();
    held += h;
  }
  EXPECT_GT(held, 1000);
  // 5 m flown (0.1 m of drift): each ball now holds only within 0.1 m of its centre.
  const View b = Take(w, Vec3(-5, 0, 1.5), M_PI);
  Remember(&memory, b);
  EXPECT_NEAR(memory.odometer(), 5.0, 1e-9);
  for (int i = 0; i < 20000; ++i) {
    const Vec3 p(2.2 * u(rng), 2.2 * u(rng), 1.5 + 0.7 * u(rng));
    ASSERT_EQ(memory.ClearedHolds(p), brute(p, 0.1)) << p.transpose();
  }
  // Flown 10 m, the drift has used up the margin: the next AddCleared drops the old balls.
  const View c = Take(w, Vec3(0, 0, 1.5), 0.0);
  Remember(&memory, c);
  EXPECT_FALSE(memory.ClearedHolds(centres[0] + Vec3(0.0, 0.0, 0.01)));
  memory.AddCleared({Vec3(1.0, 1.0, 1.0)}, 0.46);
  EXPECT_EQ(memory.cleared(), 1);
  memory.Reset();
  EXPECT_EQ(memory.cleared(), 0);
  // Switched off, nothing is kept.
  mc.keep_cleared = false;
  FrameMemory off(mc);
  off.AddCleared(centres, 0.46);
  EXPECT_EQ(off.cleared(), 0);
  EXPECT_FALSE(off.ClearedHolds(centres[0]));
}

// Turning round on the spot keeps one keyframe per direction, not the last `frames` turns: the
// approach's keyframes, taken from afar, stay. Two full turns at 30° steps leave the approach's
// frames and twelve of the spot's.
TEST(FrameMemory, TurningOnTheSpotKeepsTheApproachFrames) {
  const sim::World w = TrunkWorld();
  FrameMemoryConfig mc;
  mc.frames = 16;
  FrameMemory memory(mc);
  for (int i = 0; i <= 4; ++i) Remember(&memory, Take(w, Vec3(0.35 * i, 0, 1.5), 0.0));
  EXPECT_EQ(memory.keyframes(), 4);
  const Vec3 spot(1.4, 0, 1.5);
  // A ball only the approach's frames hold: 1 m ahead of the spot.
  const Vec3 ahead = spot + Vec3(1.0, 0.0, 0.0);
  ASSERT_TRUE(memory.BallFree(ahead, 0.3));
  for (int k = 1; k <= 24; ++k) Remember(&memory, Take(w, spot, k * M_PI / 6.0));
  EXPECT_EQ(memory.keyframes(), 4 + 12);
  Remember(&memory, Take(w, spot, M_PI / 2.0));  // the current view looks aside
  EXPECT_TRUE(memory.BallFree(ahead, 0.3));
}

// The launch ball clears what the first frame cannot see, within launch_clearance (less the
// ball's radius), and not beyond; a floor cuts it.
TEST(FrameMemory, LaunchBallClearsTheStartOnly) {
  const sim::World w = TrunkWorld();
  FrameMemoryConfig mc;
  mc.launch_clearance = 1.5;
  FrameMemory memory(mc);
  const View v = Take(w, Vec3(0, 0, 1.5), 0.0);
  Remember(&memory, v);
  EXPECT_TRUE(memory.BallFree(Vec3(0.0, 0.9, 1.5), 0.46));   // beside the camera
  EXPECT_TRUE(memory.BallFree(Vec3(-0.9, 0.0, 1.5), 0.46));  // behind it
  EXPECT_FALSE(memory.BallFree(Vec3(0.0, 1.2, 1.5), 0.46));  // beyond the ball, out of view
  mc.has_floor = true;
  mc.z_floor = 1.2;
  FrameMemory floored(mc);
  Remember(&floored, v);
  EXPECT_FALSE(floored.BallFree(Vec3(0.0, 0.9, 1.5), 0.46));  // reaches below the floor
}

}  // namespace
}  // namespace paplan::core

namespace paplan::scheduler {
namespace {

using core::Vec3;

// The blind zone: the vehicle flew past a trunk that is now beside it, nearer than
// min_check_depth and outside the image. A trajectory on from there grazes the trunk (0.3 m
// from its surface, inside the 0.46 m planning radius). The frame's pyramids and mesh cannot
// see it; the memory of the frames taken on the way in does. With the blind zone unchecked
// (RAPPIDS's rule, and this planner's before the frame memory) it passes.
TEST(FrameCollisionStage, BlindZoneIsCheckedOnTheFramesSeenOnTheWay) {
  const sim::World w = core::TrunkWorld(3.0, 0.9);
  core::PlannerConfig cfg;
  core::FrameMemory memory(cfg.memory);
  const sim::DepthCameraOptions o = core::ExactCamera();
  core::VehicleState s;
  for (double x = 0.0; x <= 2.71; x += 0.15) {  // the approach, facing +x
    s.p = Vec3(x, 0.0, 1.5);
    const core::View v = core::Take(w, s.p, 0.0);
    memory.Add(v.depth, o.camera, v.R_WC, v.t_WC);
  }
  // Now at x = 2.8, the trunk 0.2 m ahead and 0.9 m to the left: far outside the image.
  s.p = Vec3(2.8, 0.0, 1.5);
  s.v = Vec3(0.6, 0.0, 0.0);
  const core::View now = core::Take(w, s.p, 0.0);
  memory.Add(now.depth, o.camera, now.R_WC, now.t_WC);
  const auto stage = FrameCollisionStage::Create(now.depth, o.camera, s, cfg, nullptr, &memory).value();
  // A turn to the left, all of it nearer than min_check_depth: 0.36 m from the trunk's surface.
  const core::Trajectory graze = core::Trajectory::MinJerk(s.p, s.v, Vec3::Zero(), Vec3(3.75, 2.0, 1.5), 3.0);
  double clearance = 1e9;
  for (int k = 0; k <= 300; ++k) clearance = std::min(clearance, w.Distance(graze.Position(3.0 * k / 300)));
  ASSERT_LT(clearance, cfg.radius_plan);
  ASSERT_GT(clearance, cfg.radius_true);
  EXPECT_FALSE(stage->IsFree(graze, 0));
  EXPECT_FALSE(stage->BlindZoneFree(graze));
  EXPECT_TRUE(stage->Verify(graze));  // the mesh leaves the first metre out
  // Away from the trunk (to the right) the remembered frames clear it.
  const core::Trajectory away = core::Trajectory::MinJerk(s.p, s.v, Vec3::Zero(), Vec3(4.5, -1.5, 1.5), 3.0);
  double away_clearance = 1e9;
  for (int k = 0; k <= 300; ++k) away_clearance = std::min(away_clearance, w.Distance(away.Position(3.0 * k / 300)));
  ASSERT_GT(away_clearance, cfg.radius_plan + 0.1);
  EXPECT_TRUE(stage->BlindZoneFree(away));

  core::PlannerConfig unchecked = cfg;
  unchecked.blind_zone = core::BlindZone::kUnchecked;
  const auto rappids = FrameCollisionStage::Create(now.depth, o.camera, s, unchecked, nullptr, &memory).value();
  EXPECT_TRUE(rappids->BlindZoneFree(graze));
  EXPECT_TRUE(rappids->IsFree(graze, 0));  // the pyramids alone pass it
}

// Keeping an incumbent the view has left: the vehicle turns its camera 100° away from the
// trajectory it follows. The new frame sees none of the rest; the frame it was chosen on still
// clears it. Without that memory the rest is not cleared, but nothing is measured on it and
// the drift since it was cleared is far inside the margin, so it is not braked on either.
TEST(RecedingHorizon, KeepsAnIncumbentTheViewHasLeftWhileTheMemoryClearsIt) {
  const sim::World w = core::TrunkWorld(3.0, 2.5);
  const sim::DepthCameraOptions o = core::ExactCamera();
  FrameInput in = testing::RoomScene(4);
  in.camera = o.camera;
  in.config.k_perc = 0.0;
  in.config.candidates = 256;
  in.state = core::VehicleState();
  in.state.p = Vec3(0.0, 0.0, 1.5);
  in.goal = Vec3(10.0, 0.0, 1.5);
  core::FrameMemoryConfig none;
  none.frames = 0;
  none.launch_clearance = 0.0;
  core::FrameMemory memory(in.config.memory), forgetful(none);
  auto frame = [&](double yaw, core::FrameMemory* m) {
    in.state.R_WB = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
    in.yaw = yaw;
    const core::View v = core::Take(w, in.state.p, yaw);
    m->Add(v.depth, o.camera, v.R_WC, v.t_WC);
    return FrameCollisionStage::Create(v.depth, o.camera, in.state, in.config, nullptr, m).value();
  };
  RecedingHorizonPlanner planner;
  auto first = frame(0.0, &memory);
  const StepResult r0 = planner.Step(in, 0.0, *first).value();
  ASSERT_TRUE(r0.switched);
  ASSERT_TRUE(r0.stop.has_value());
  const Incumbent inc = *planner.incumbent();
  testing::FollowTo(inc.trajectory(), inc.t_start, 0.3, &in);
  const FrameInput at_turn = in;

  RecedingHorizonPlanner without = planner;
  auto turned = frame(100.0 * M_PI / 180.0, &memory);
  const StepResult r1 = planner.Step(in, 0.3, *turned).value();
  EXPECT_TRUE(r1.incumbent_verified);
  EXPECT_NE(r1.status, StepStatus::kBraking);
  EXPECT_TRUE(r1.stop.has_value());

  in = at_turn;
  auto alone = frame(100.0 * M_PI / 180.0, &forgetful);
  const StepResult r2 = without.Step(in, 0.3, *alone).value();
  EXPECT_FALSE(r2.incumbent_verified);
  EXPECT_FALSE(r2.obstacle_seen);
  EXPECT_NE(r2.status, StepStatus::kBraking);
}

// A dead end that no view can clear a way out of: the vehicle flies at a wall 2.4 m ahead, the
// goal behind it, and comes to rest about 0.6 m in front of it. The estimator is taken to drift
// up to 10 % of the path (memory_drift_per_m 0.1): the current view cannot see the vehicle's own
// ball (it reaches the camera), and the approach's views, 1.8 m back, would have to clear it
// grown by up to 0.18 m, which the wall leaves no room for. With the balls cleared on the way in
// kept (memory_keep_cleared, the default) the way out turns in place (yaw_mode aware): the true
// ball at the rest is inside the ball cleared round the end of the trajectory that brought the
// vehicle there, cleared on a frame taken a few centimetres before. Without them nothing clears
// and the vehicle hovers.
TEST(PlannerSession, TurnsInPlaceAtADeadEndOnTheBallsClearedOnTheWayIn) {
  sim::World w("dead end");
  w.AddPlane(sim::VerticalPlane(Vec3(2.4, 0.0, 3.0), Vec3(-1.0, 0.0, 0.0), 10.0, 3.0), 0.0, "wall");
  w.AddPlane(sim::HorizontalPlane(Vec3(2.0, 0.0, 0.0), 12.0, 12.0, true), 0.0, "ground", false);
  ASSERT_TRUE(w.Build(1).ok());
  const sim::DepthCameraOptions o = core::ExactCamera();
  const auto fly = [&](bool keep_cleared, int* way_outs, std::optional<Choice>* first_way_out) {
    core::PlannerConfig config(core::Profile::kPaper);  // the rule under test alone
    config.candidates = 256;
    config.seed = 7;
    config.k_perc = 0.0;
    config.yaw_mode = core::YawMode::kAware;
    config.memory.keep_cleared = keep_cleared;
    config.memory.drift_per_m = 0.1;
    PlannerSession session(config);
    FrameData frame;
    frame.camera = o.camera;
    frame.state.p = Vec3(0.0, 0.0, 1.5);
    frame.goal = Vec3(6.0, 0.0, 1.5);
    *way_outs = 0;
    int at_rest = 0;
    for (int k = 0; k < 150 && at_rest < 30; ++k) {
      const double t = k / 15.0;
      const core::View v = core::Take(w, frame.state.p, 0.0);
      const StepResult r = session.Step(frame, v.depth, t).value();
      if (r.way_out) {
        if (*way_outs == 0) *first_way_out = session.incumbent()->choice;
        ++*way_outs;
      }
      if (session.incumbent()) {
        const Incumbent& inc = *session.incumbent();
        testing::FollowTo(inc.trajectory(), inc.t_start, std::min(t + 1.0 / 15.0, inc.t_start + inc.choice.T), &frame);
      }
      at_rest = frame.state.v.norm() < 1e-3 ? at_rest + 1 : 0;
    }
    return frame.state.p;
  };
  int kept = 0, forgotten = 0;
  std::optional<Choice> turn, none;
  const Vec3 rest = fly(true, &kept, &turn);
  EXPECT_GT(rest.x(), 1.0);
  EXPECT_LT(rest.x() + 0.46, 2.4);
  ASSERT_GE(kept, 1);
  ASSERT_TRUE(turn.has_value());
  EXPECT_TRUE(std::isfinite(turn->yaw_end));  // a turn in place
  EXPECT_LT((turn->pf - turn->p0).norm(), 1e-9);
  EXPECT_LT((fly(false, &forgotten, &none) - rest).norm(), 0.05);  // (about) the same rest
  EXPECT_EQ(forgotten, 0);
}

}  // namespace
}  // namespace paplan::scheduler
