#include "sim_planner.h"

#include <cstdio>
#include <memory>
#include <stdexcept>

#include "paplan/kernels/depth_mesh.h"
#include "paplan/scheduler/frame_collision.h"
#include "paplan/scheduler/planner.h"

namespace paplan::tools {

sim::PlannerFn MakeSimPlanner(const SimPlannerOptions& options) {
  auto planner = std::make_shared<scheduler::RecedingHorizonPlanner>();
  // The safety net's Embree mesh, kept from frame to frame: every depth frame of a flight has
  // the same size, so the stage rebuilds it in place instead of allocating a new BVH. Owned by
  // the PlannerFn, so it outlives every frame's stage (a local of one call).
  auto mesh_cache = std::make_shared<kernels::DepthMeshCache>();
  return [options, planner, mesh_cache](const sim::PlanRequest& req) -> sim::PlanResult {
    if (req.frame == 0) planner->Reset();
    scheduler::FrameInput in;
    in.camera = req.depth_camera;
    in.vio_camera = req.vio_camera;
    in.state = req.estimated_state;
    in.yaw = req.estimated_yaw;
    in.goal = req.goal;
    in.features = req.vio_landmarks;
    in.config = options.config;
    in.config.k_perc = req.k_perc;
    in.config.seed = req.seed;
    in.config.yaw_hold_radius = req.yaw_hold_radius;
    if (in.config.candidates <= 0) in.config.candidates = 1000;  // deterministic flights

    // The vehicle flies the rest of its trajectory from the estimate: that is the incumbent.
    if (req.has_incumbent) {
      scheduler::Incumbent inc;
      const core::Trajectory& tr = req.incumbent;
      inc.choice.p0 = tr.Position(0.0);
      inc.choice.v0 = tr.Velocity(0.0);
      inc.choice.a0 = tr.Acceleration(0.0);
      inc.choice.pf = tr.Position(tr.duration());
      inc.choice.T = tr.duration();
      inc.choice.yaw0 = req.estimated_yaw;
      inc.t_start = req.time_s;
      planner->SetIncumbent(inc);
    } else {
      planner->Reset();
    }

    auto collision = scheduler::FrameCollisionStage::Create(req.depth, req.depth_camera, req.estimated_state,
                                                             in.config, /*deterministic=*/true, mesh_cache.get());
    if (!collision.ok()) throw std::runtime_error(collision.status().message());
    auto step = planner->Step(in, req.time_s, **collision, options.backend);
    if (!step.ok()) throw std::runtime_error(step.status().message());

    if (options.verbose) {
      const scheduler::Counters& c = step->frame.counters;
      std::fprintf(stderr,
                   "plan: frame %d t %.2f s: %s, %zu landmarks, generated %lld pruned %lld infeasible %lld colliding %lld "
                   "degenerate %lld evaluated %lld pyramids %lld, mesh %.3f ms, frame %.2f ms%s\n",
                   req.frame, req.time_s, scheduler::ToString(step->status), req.vio_landmarks.size(), c.generated,
                   c.pruned, c.infeasible, c.colliding, c.perception_degenerate, c.evaluated, c.pyramids,
                   c.stage_ms.verifier_build_ms, c.stage_ms.total_ms, step->switched ? ", switched" : "");
    }
    sim::PlanResult out;
    out.status = scheduler::ToString(step->status);
    if (step->switched) {
      out.ok = true;
      out.trajectory = planner->incumbent()->trajectory();
    } else if (step->status == scheduler::StepStatus::kOk) {
      out.status = "kept";
    }
    return out;
  };
}

}  // namespace paplan::tools
