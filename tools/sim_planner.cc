#include "sim_planner.h"

#include <algorithm>
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>

#include "paplan/scheduler/planner_session.h"

namespace paplan::tools {

core::Expected<SimPlannerOptions> ResolveSimPlanner(const nlohmann::json& planner, const std::string& path) {
  if (planner.is_object() && planner.contains("seed"))
    return core::Status::InvalidArgument(path + ".seed: the simulator derives the planner's seed from the runs' seed (--seed)");
  auto config = core::ParsePlannerConfig(planner, path);
  if (!config.ok()) return config.status();
  SimPlannerOptions popt;
  popt.config = std::move(config).value();
  if (!planner.contains("z_floor")) {
    popt.config.has_floor = true;
    popt.config.z_floor = kSimMinHeightM;
  }
  if (popt.config.budget_ms <= 0.0 && popt.config.candidates <= 0) popt.config.candidates = kSimCandidates;
  return popt;
}

void FollowPlanner(const core::PlannerConfig& config, sim::SimOptions* options) {
  options->yaw_mode = config.yaw_mode;
  options->depth_policy = config.depth;
}

std::string FaultResponse(const scheduler::StepResult& step) {
  const scheduler::FrameFaults& f = step.faults;
  std::string out;
  const auto add = [&out](bool on, const char* name) {
    if (!on) return;
    if (!out.empty()) out += '+';
    out += name;
  };
  add(!f.reject_reason.empty(), "rejected");
  add(f.gap, "gap");
  add(f.off_track, "off_track");
  add(step.rebased, "rebased");
  add(f.vio_lost, "vio_lost");
  add(f.depth_blind, "depth_blind");
  add(f.starved, "starved");
  return out;
}

sim::PlannerFn MakeSimPlanner(const SimPlannerOptions& options) {
  // One session per flight: the incumbent, the margin and the safety net's mesh storage live in
  // it from frame to frame. Shared by the copies of the PlannerFn.
  auto session = std::make_shared<scheduler::PlannerSession>(options.config, options.backend);
  return [options, session](const sim::PlanRequest& req) -> sim::PlanResult {
    if (req.frame == 0) {
      // A new flight: the request's perception weight, seed and yaw rule are the flight's, the
      // same at every frame of it (sim/closed_loop.h).
      core::PlannerConfig cfg = options.config;
      cfg.k_perc = req.k_perc;
      cfg.seed = req.seed;  // the flight's: the session derives each frame's (FrameSeed)
      cfg.yaw_hold_radius = req.yaw_hold_radius;
      cfg.yaw_mode = req.yaw_mode;
      session->Reconfigure(cfg);
      session->Reset();
    }
    scheduler::FrameData in;
    in.camera = req.depth_camera;
    in.vio_camera = req.vio_camera;
    in.state = req.estimated_state;
    in.yaw = req.estimated_yaw;
    in.goal = req.goal;
    in.features = req.vio_landmarks;
    in.vio_lost = req.vio_lost;
    in.position_std_m = req.position_std_m;

    // The session keeps its own incumbent from frame to frame, as the ROS node's does: the
    // vehicle flies what the session chose, and the session's off-track rule re-plans the rest
    // from the estimate when the estimate leaves it (a gust, the estimate's drift or jump).
    auto step = session->Step(in, req.depth, req.time_s);
    if (!step.ok()) throw std::runtime_error(step.status().message());

    if (options.verbose) {
      const scheduler::Counters& c = step->frame.counters;
      // The nearest valid depth in the image, and in its central third (what is straight ahead).
      double nearest = std::numeric_limits<double>::infinity(), ahead = nearest;
      const int w = req.depth.width(), h = req.depth.height();
      for (int v = 0; v < h; ++v)
        for (int u = 0; u < w; ++u) {
          if (!req.depth.valid(u, v)) continue;
          const double z = req.depth.at(u, v);
          nearest = std::min(nearest, z);
          if (3 * u >= w && 3 * u < 2 * w && 3 * v >= h && 3 * v < 2 * h) ahead = std::min(ahead, z);
        }
      std::fprintf(stderr,
                   "plan: frame %d t %.2f s at (%.2f, %.2f, %.2f) yaw %.2f %.2f m/s: %s, %zu landmarks, generated %lld pruned %lld infeasible %lld colliding %lld "
                   "degenerate %lld evaluated %lld pyramids %lld, rejected: safety net %lld blind zone %lld, "
                   "memory accepts %lld rescued %lld, keyframes %d, nearest depth %.2f m (ahead %.2f m), mesh %.3f ms, frame %.2f ms%s\n",
                   req.frame, req.time_s, req.estimated_state.p.x(), req.estimated_state.p.y(),
                   req.estimated_state.p.z(), req.estimated_yaw, req.estimated_state.v.norm(), scheduler::ToString(step->status), req.vio_landmarks.size(), c.generated(),
                   c.pruned(), c.infeasible(), c.colliding(), c.perception_degenerate(), c.evaluated(), c.pyramids,
                   c.safety_net_rejections, c.blind_zone_rejections, c.memory_accepts, c.rescued,
                   session->memory().keyframes(), nearest, ahead,
                   c.stage_ms.verifier_build_ms, c.stage_ms.total_ms, step->switched ? ", switched" : "");
    }
    sim::PlanResult out;
    out.status = scheduler::ToString(step->status);
    out.response = FaultResponse(*step);
    if (step->switched) {
      out.ok = true;
      out.trajectory = session->incumbent()->trajectory();
      const scheduler::Choice& c = session->incumbent()->choice;
      out.yaw = {c.yaw_end, c.yaw0.rate, c.yaw0.acceleration};
    } else if (step->status == scheduler::StepStatus::kOk) {
      out.status = "kept";
    }
    return out;
  };
}

}  // namespace paplan::tools
