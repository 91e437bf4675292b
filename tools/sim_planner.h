// The product's planner behind the simulator's PlannerFn: each PlanRequest becomes one
// receding-horizon step of scheduler::RecedingHorizonPlanner on the frame's RAPPIDS pyramids
// (scheduler::FrameCollisionStage), in deterministic mode so that a seed fixes a whole flight.
#pragma once

#include "paplan/core/config.h"
#include "paplan/kernels/perception_engine.h"
#include "sim/closed_loop.h"

namespace paplan::tools {

struct SimPlannerOptions {
  core::PlannerConfig config;  // k_perc and seed are taken from each request
  kernels::Backend backend = kernels::Backend::kSimd;
  bool verbose = false;  // one stderr line per frame with the planner's counters
};

// A PlannerFn that owns its RecedingHorizonPlanner and a kernels::DepthMeshCache (the safety
// net's mesh is rebuilt in place from frame to frame); it starts afresh at request.frame == 0.
// Copies of the PlannerFn share both, so one flight at a time per PlannerFn.
sim::PlannerFn MakeSimPlanner(const SimPlannerOptions& options);

}  // namespace paplan::tools
