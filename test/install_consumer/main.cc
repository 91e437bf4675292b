// Plans one frame through paplan's installed library: a wall 6 m ahead, the goal behind it.
#include <cstdio>
#include <vector>

#include "paplan/scheduler/planner_session.h"

int main() {
  using namespace paplan;
  core::PlannerConfig config;
  config.candidates = 500;  // deterministic mode
  config.seed = 1;
  scheduler::PlannerSession planner(config, kernels::FastestBackend());

  scheduler::FrameData frame;  // the vehicle at rest at the origin, level; the camera looks along x
  frame.camera.width = 160;
  frame.camera.height = 120;
  frame.camera.fx = frame.camera.fy = 96.66;
  frame.camera.cx = 80;
  frame.camera.cy = 60;
  const auto depth = core::DepthImage::FromMetres(160, 120, std::vector<float>(160 * 120, 6.0f), core::DepthPolicy{});
  frame.goal = core::Vec3(10.0, 0.0, 0.0);
  for (int i = -2; i <= 2; ++i)  // 25 features on the wall
    for (int j = -2; j <= 2; ++j) frame.features.emplace_back(6.0, 0.8 * i, 0.6 * j);

  const auto step = planner.Step(frame, depth, /*t=*/0.0);
  if (!step.ok() || !planner.incumbent()) {
    std::fprintf(stderr, "no plan: %s\n", step.ok() ? scheduler::ToString(step->status) : step.status().message().c_str());
    return 1;
  }
  const scheduler::Choice& best = planner.incumbent()->choice;
  std::printf("plan: end point (%.3f, %.3f, %.3f) m after %.3f s\n", best.pf.x(), best.pf.y(), best.pf.z(), best.T);
}
