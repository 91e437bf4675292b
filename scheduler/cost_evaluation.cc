#include "paplan/scheduler/cost_evaluation.h"

#include <cmath>

namespace paplan::scheduler {

core::Trajectory BuildTrajectory(const core::CandidateSpec& s) {
  return core::Trajectory::MinJerk(s.p0, s.v0, s.a0, s.pf, s.T);
}

core::YawProfile BuildYaw(const core::CandidateSpec& s, const core::Trajectory& traj, const core::Vec3& goal,
                          double hold_radius) {
  const double yaw0 = s.has_yaw0 ? s.yaw0 : 0.0;
  return core::YawProfile(traj, goal, yaw0, hold_radius);
}

std::vector<CandidateCost> EvaluateCostScenario(const core::CostScenario& sc) {
  std::vector<CandidateCost> out;
  out.reserve(sc.candidates.size());
  for (const core::CandidateSpec& spec : sc.candidates) {
    const core::Trajectory traj = BuildTrajectory(spec);
    const core::YawProfile yaw = BuildYaw(spec, traj, sc.goal, sc.yaw_hold_radius);
    const auto poses = kernels::SamplePoses(traj, yaw, sc.perception.sample_dt);
    kernels::PerceptionCost pc =
        kernels::PerceptionCostReference(poses, sc.camera, sc.features, sc.perception.min_visible_features);
    CandidateCost c;
    c.c_perc = pc.c_perc;
    c.c_speed = kernels::SpeedCost(traj, sc.goal);
    c.samples = std::move(pc.samples);
    out.push_back(std::move(c));
  }
  return out;
}

}  // namespace paplan::scheduler
