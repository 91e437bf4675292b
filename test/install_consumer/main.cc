// Plans one frame through paplan's installed library: a wall 6 m ahead, the goal behind it.
#include <cstdio>
#include <vector>

#include "paplan/scheduler/frame_collision.h"
#include "paplan/scheduler/frame_planner.h"

int main() {
  using namespace paplan;
  scheduler::FrameInput in;  // the vehicle at rest at the origin, level; the camera looks along x
  in.camera.width = 160;
  in.camera.height = 120;
  in.camera.fx = in.camera.fy = 96.66;
  in.camera.cx = 80;
  in.camera.cy = 60;
  const auto depth = core::DepthImage::FromMetres(160, 120, std::vector<float>(160 * 120, 6.0f), core::DepthPolicy{});
  in.goal = core::Vec3(10.0, 0.0, 0.0);
  for (int i = -2; i <= 2; ++i)  // 25 features on the wall
    for (int j = -2; j <= 2; ++j) in.features.emplace_back(6.0, 0.8 * i, 0.6 * j);
  in.config.candidates = 500;  // deterministic mode
  in.config.seed = 1;
  auto stage = scheduler::FrameCollisionStage::Create(depth, in.camera, in.state, in.config, true);
  if (!stage.ok()) {
    std::fprintf(stderr, "%s\n", stage.status().message().c_str());
    return 1;
  }
  const auto result = scheduler::PlanFrame(in, **stage);
  if (!result.ok() || !result->best) {
    std::fprintf(stderr, "no plan: %s\n", result.ok() ? "no candidate passed" : result.status().message().c_str());
    return 1;
  }
  const core::Vec3& pf = result->best->pf;
  std::printf("plan: end point (%.3f, %.3f, %.3f) m after %.3f s\n", pf.x(), pf.y(), pf.z(), result->best->T);
}
