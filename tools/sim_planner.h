// The product's planner behind the simulator's PlannerFn: each PlanRequest becomes one
// receding-horizon step of a scheduler::PlannerSession, in deterministic mode (a seed fixes a
// whole flight) unless a frame budget is given.
#pragma once

#include "paplan/core/config.h"
#include "paplan/kernels/perception_engine.h"
#include "sim/closed_loop.h"

namespace paplan::tools {

struct SimPlannerOptions {
  core::PlannerConfig config;  // k_perc and seed are taken from each request
  // > 0: budget mode, each frame planned until this budget (wall time; the flight is then not
  // reproducible); otherwise config.candidates per frame (default 1000), deterministically.
  double budget_ms = 0.0;
  kernels::Backend backend = kernels::Backend::kSimd;
  bool verbose = false;  // one stderr line per frame with the planner's counters
};

// A PlannerFn that owns its PlannerSession (the incumbent, the margin, and the safety net's
// mesh storage, rebuilt in place from frame to frame); it starts afresh at request.frame == 0.
// Copies of the PlannerFn share it, so one flight at a time per PlannerFn.
sim::PlannerFn MakeSimPlanner(const SimPlannerOptions& options);

}  // namespace paplan::tools
