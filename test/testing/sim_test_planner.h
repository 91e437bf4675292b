// A simple planner for the simulator's tests (not the project's planner; that one is the
// scheduler's). It sees only the PlanRequest: the depth image at the estimated pose and the
// VIO estimate, never the world.
//
// Candidates: min-jerk trajectories from the estimated state to points 1–3 m away, straight at
// the goal and fanned out to either side of it at the goal's height, with durations of 1.5–4 s
// (and the goal itself when it is that close). It keeps the one with the best (lowest) c_speed
// whose samples, every 0.05 s, stay under v_max and, beyond free_radius from the camera, inside
// the depth image's field of view and at least `radius` from every valid depth pixel
// (deprojected, every pixel_stride-th row and column), and whose end point keeps end_clearance
// from them (so that it turns early rather than stopping in front of an obstacle that it cannot
// see round). No candidate: ok = false.
#pragma once

#include <cmath>
#include <vector>

#include "paplan/kernels/perception_reference.h"
#include "sim/closed_loop.h"

namespace paplan::testing {

struct TestPlannerOptions {
  double radius = 0.46;          // m, SPEC §10 planning radius
  double v_max = 1.5;            // m/s
  double free_radius = 0.3;      // m around the camera taken as free
  double end_clearance = 1.0;    // m the end point keeps from every depth point
  int pixel_stride = 4;
};

inline sim::PlanResult StraightLinePlanner(const sim::PlanRequest& req, const TestPlannerOptions& o = {}) {
  using core::Vec3;
  const core::VehicleState& s = req.estimated_state;
  const core::Camera& cam = req.depth_camera;
  const core::Mat3 R_WC = s.R_WB * cam.R_BC;
  const Vec3 c_W = s.p + s.R_WB * cam.t_BC;
  std::vector<Vec3> points;  // camera frame
  for (int v = 0; v < req.depth.height(); v += o.pixel_stride)
    for (int u = 0; u < req.depth.width(); u += o.pixel_stride)
      if (req.depth.valid(u, v)) points.push_back(cam.Deproject(u, v, req.depth.at(u, v)));

  auto clear = [&](const core::Trajectory& traj) {
    const Vec3 end = R_WC.transpose() * (traj.Position(traj.duration()) - c_W);
    for (const Vec3& q : points)
      if ((q - end).squaredNorm() < o.end_clearance * o.end_clearance) return false;
    for (double t = 0.0; t <= traj.duration() + 1e-9; t += 0.05) {
      if (traj.Velocity(t).norm() > o.v_max) return false;
      const Vec3 p = R_WC.transpose() * (traj.Position(t) - c_W);
      if (p.norm() < o.free_radius) continue;  // where the vehicle is: free
      if (!(p.z() > 0.0) || !cam.InImage(cam.Project(p).x(), cam.Project(p).y())) return false;
      for (const Vec3& q : points)
        if ((q - p).squaredNorm() < o.radius * o.radius) return false;
    }
    return true;
  };

  const Vec3 to_goal = req.goal - s.p;
  const double heading = std::atan2(to_goal.y(), to_goal.x());
  const double goal_distance = to_goal.norm();
  std::vector<Vec3> ends;
  if (goal_distance <= 3.0) ends.push_back(req.goal);
  for (double d : {1.0, 2.0, 3.0})
    for (double a : {0.0, 0.25, -0.25, 0.5, -0.5, 0.75, -0.75}) {
      if (a == 0.0 && d >= goal_distance) continue;
      ends.push_back(Vec3(s.p.x() + d * std::cos(heading + a), s.p.y() + d * std::sin(heading + a), req.goal.z()));
    }
  sim::PlanResult best;
  double best_cost = 0.0;
  for (const Vec3& end : ends)
    for (double T : {1.5, 2.0, 3.0, 4.0}) {
      const core::Trajectory traj = core::Trajectory::MinJerk(s.p, s.v, s.a, end, T);
      const double cost = kernels::SpeedCost(traj, req.goal);
      if (best.ok && cost >= best_cost) continue;
      if (!clear(traj)) continue;
      best.ok = true;
      best.trajectory = traj;
      best_cost = cost;
    }
  best.status = best.ok ? "ok" : "no_solution";
  return best;
}

}  // namespace paplan::testing
