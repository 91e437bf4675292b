// The product's planner behind the simulator's PlannerFn: each PlanRequest becomes one
// receding-horizon step of a scheduler::PlannerSession, in deterministic mode (a seed fixes a
// whole flight) unless planner.budget_ms is given.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "paplan/core/config.h"
#include "paplan/core/status.h"
#include "paplan/kernels/perception_engine.h"
#include "paplan/scheduler/planner.h"
#include "sim/closed_loop.h"

namespace paplan::tools {

struct SimPlannerOptions {
  // k_perc, the seed and the yaw rule are the flight's, taken from its first request (frame 0;
  // PlannerSession::Reconfigure). Its mode is the flight's: config.candidates
  // per frame, deterministically, or config.budget_ms (wall time: the flight is then not
  // reproducible); ResolveSimPlanner sets one of them.
  core::PlannerConfig config;
  kernels::Backend backend = kernels::Backend::kSimd;
  bool verbose = false;  // one stderr line per frame with the planner's counters
};

// The minimum height the simulator's planner flies at (planner.z_floor unless one is given), m:
// every world's ground is at z = 0, and the planning sphere must not meet it.
inline constexpr double kSimMinHeightM = 0.6;
// Candidates per frame of a simulated flight unless planner.candidates or budget_ms is given.
inline constexpr long long kSimCandidates = 3000;

// The simulator's planner from a `planner` object (the FRAME.json one, SPEC §9; `paplan sim
// --planner FILE.json`, its flags, Python's paplan.sim(config=...)), read by ParsePlannerConfig
// like every other entry point's. What the simulator adds: the floor at kSimMinHeightM (the
// worlds' ground) unless z_floor is given, and deterministic flights of kSimCandidates per
// frame unless candidates or budget_ms is given. `seed` is an error: the runs' seed derives the
// planner's (sim/closed_loop.h). Errors name the field under `path`.
core::Expected<SimPlannerOptions> ResolveSimPlanner(const nlohmann::json& planner, const std::string& path = "planner");

// What a flight takes from its planner's configuration: the vehicle flies the yaw rule the
// planner plans with, and the depth sensor's invalid pixels follow the planner's invalid_depth
// policy, as a real sensor's image does. Shared by `paplan sim` and Python's paplan.sim.
void FollowPlanner(const core::PlannerConfig& config, sim::SimOptions* options);

// The step's fault responses as one label, its parts joined by '+' in this order: rejected,
// gap, off_track, rebased, vio_lost, depth_blind, starved; "" for none (sim::PlanResult::response).
std::string FaultResponse(const scheduler::StepResult& step);

// A PlannerFn that owns its PlannerSession (the incumbent, the margin, and the safety net's
// mesh storage, rebuilt in place from frame to frame); it starts afresh at request.frame == 0.
// Copies of the PlannerFn share it, so one flight at a time per PlannerFn.
sim::PlannerFn MakeSimPlanner(const SimPlannerOptions& options);

}  // namespace paplan::tools
