// Perception and speed cost of explicitly given candidates, with no collision check: the
// engine behind `paplan cost` (SPEC §9) and `paplan demo`.
#pragma once

#include <vector>

#include "paplan/core/cost_scenario.h"
#include "paplan/core/status.h"
#include "paplan/kernels/perception_engine.h"
#include "paplan/kernels/perception_reference.h"

namespace paplan::scheduler {

struct CandidateCost {
  double c_perc = kernels::kInfiniteCost;  // +∞ when degenerate
  double c_speed = 0.0;
  std::vector<kernels::SampleCost> samples;
};

// Evaluates every candidate of the scenario with the float64 reference.
std::vector<CandidateCost> EvaluateCostScenario(const core::CostScenario& scenario);

// The same with a perception engine of any backend (SPEC §9 `--backend`): the candidates become
// one CandidateBatch, in order. Fails when the engine rejects the scene or its device fails.
core::Expected<std::vector<CandidateCost>> EvaluateCostScenario(const core::CostScenario& scenario,
                                                                kernels::PerceptionEngine& engine);

// The trajectory and yaw of one candidate spec. yaw0, the vehicle's current yaw, matters only
// when the trajectory starts inside the hold radius; without it it is 0 (docs/input_formats.md).
core::Trajectory BuildTrajectory(const core::CandidateSpec& spec);
core::YawProfile BuildYaw(const core::CandidateSpec& spec, const core::Trajectory& traj,
                          const core::Vec3& goal, double hold_radius);

}  // namespace paplan::scheduler
