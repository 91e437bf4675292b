#include "paplan/scheduler/cost_evaluation.h"

#include <cmath>

#include "paplan/core/candidate_batch.h"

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

core::Expected<std::vector<CandidateCost>> EvaluateCostScenario(const core::CostScenario& sc,
                                                                kernels::PerceptionEngine& engine) {
  core::CandidateBatch batch(sc.goal, sc.yaw_hold_radius);
  batch.Reserve(static_cast<int>(sc.candidates.size()));
  for (std::size_t i = 0; i < sc.candidates.size(); ++i) {
    const core::CandidateSpec& s = sc.candidates[i];
    // yaw0 as BuildYaw: the spec's, else 0.
    batch.Add(s.p0, s.v0, s.a0, s.pf, s.T, s.has_yaw0 ? s.yaw0 : 0.0, i);
  }
  if (core::Status st = engine.SetScene(sc.camera, sc.perception, sc.features); !st.ok()) return st;
  kernels::PerceptionDetail detail;
  if (core::Status st = engine.EvaluatePending(&batch, &detail); !st.ok()) return st;
  std::vector<CandidateCost> out(sc.candidates.size());
  for (int i = 0; i < batch.size(); ++i) {
    CandidateCost& c = out[static_cast<std::size_t>(i)];
    c.c_perc = batch.c_perc()[i];
    c.c_speed = batch.c_speed()[i];  // the expression of kernels::SpeedCost, on the same polynomial
    c.samples.assign(detail.samples.begin() + detail.first[static_cast<std::size_t>(i)],
                     detail.samples.begin() + detail.first[static_cast<std::size_t>(i) + 1]);
  }
  return out;
}

}  // namespace paplan::scheduler
