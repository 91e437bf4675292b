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

// A PlannerFn that owns its RecedingHorizonPlanner; it starts afresh at request.frame == 0.
sim::PlannerFn MakeSimPlanner(const SimPlannerOptions& options);

}  // namespace paplan::tools
