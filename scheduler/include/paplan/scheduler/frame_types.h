// The types of one planning frame (SPEC §7–9): what a frame is planned from (FrameData, with the
// configuration FrameInput), what it returns (FrameResult: the choice, its costs and the SPEC §9
// counters), and how the counters of workers and frames add up. The planning itself is
// frame_planner.h.
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "paplan/core/camera.h"
#include "paplan/core/candidate_batch.h"
#include "paplan/core/candidate_sampler.h"
#include "paplan/core/config.h"
#include "paplan/core/frame.h"
#include "paplan/core/trajectory.h"

namespace paplan::scheduler {

// What one depth frame brings, besides the image itself. All vectors in the world frame.
struct FrameData {
  core::Camera camera;  // the depth camera: candidates are sampled in its image (SPEC §2)
  // The camera the VIO tracks features with, when it is not the depth camera (perception
  // cost, SPEC §6: its exposure and σ_n set the blur).
  std::optional<core::Camera> vio_camera;
  const core::Camera& perception_camera() const { return vio_camera ? *vio_camera : camera; }
  core::VehicleState state;  // p, v, a, R_WB at the frame's capture time
  // The current yaw: its angle is held if a candidate starts inside the hold radius; under
  // yaw_mode aware candidates start from its rate and acceleration too. RecedingHorizonPlanner::
  // Step sets those to the incumbent's at the frame's time, so that the yaw rate is continuous
  // across replans; at rest (0) for a one-off frame.
  core::YawState yaw;
  core::Vec3 goal = core::Vec3::Zero();
  std::vector<core::Vec3> features;
  // Per feature, carried for the perception models; SPEC §6's cost ignores them. Each is empty
  // or the same size as `features` (element i belongs to features[i]): the VIO's feature ids,
  // and the features' 3×3 position covariances in the world frame (m²).
  std::vector<std::int64_t> feature_ids;
  std::vector<core::Mat3> feature_covariances;
  bool record_candidates = false;  // fill FrameResult::candidates (for plots; costs memory)
  // The estimator's health (docs/safety.md, "Faults in flight"): vio_lost when it says it
  // has failed or is re-initialising; position_std_m, the mean of its position standard
  // deviations (m), when it gives one (NaN: unknown). Either one over its bound
  // (config.vio_max_std_m) makes PlannerSession::Step stop and hold.
  bool vio_lost = false;
  double position_std_m = std::numeric_limits<double>::quiet_NaN();
};

// A candidate ending within this distance (m) of a dead end costs rest_cost more.
inline constexpr double kDeadEndRadius = 1.0;

// What one frame is planned from: its data and the planner's configuration.
struct FrameInput : FrameData {
  core::PlannerConfig config;
  double odometer = 0.0;  // m, the estimated path flown so far (PlannerSession: its frame memory's)
  // Dead ends (RecedingHorizonPlanner: where the vehicle came to rest with nothing free and took
  // a way out): a candidate ending within kDeadEndRadius of one costs config.rest_cost more.
  std::vector<core::Vec3> dead_ends;
};

// The frame data of a parsed FRAME.json (SPEC §9); its `planner` block is the configuration.
FrameData FrameDataOf(const core::Frame& frame);

// Where one candidate ended (FrameInput::record_candidates).
struct CandidateRecord {
  std::uint64_t id = 0;
  core::Vec3 pf = core::Vec3::Zero();  // world frame
  double T = 0.0;
  core::Stage stage = core::Stage::kPending;
  // Its c_tot when stage is kEvaluated (the cost it was ranked by), NaN otherwise.
  double c_tot = std::numeric_limits<double>::quiet_NaN();
};

// A candidate with its costs.
struct Choice {
  core::Vec3 p0 = core::Vec3::Zero(), v0 = core::Vec3::Zero(), a0 = core::Vec3::Zero(), pf = core::Vec3::Zero();
  double T = 0.0;
  // The yaw at the start: its angle (held inside the hold radius); under yaw_mode aware its rate
  // and acceleration too.
  core::YawState yaw0;
  // The end yaw under yaw_mode aware (the yaw goes from yaw0 to it, core/yaw_policy.h); NaN
  // under the other modes, whose yaw follows from the trajectory.
  double yaw_end = std::numeric_limits<double>::quiet_NaN();
  double c_perc = 0.0, c_speed = 0.0, c_tot = 0.0;
  std::uint64_t id = 0;  // candidate index within the frame
  core::Trajectory trajectory() const { return core::Trajectory::MinJerk(p0, v0, a0, pf, T); }
  // Its yaw along trajectory() under `policy` (the frame's, PlannerConfig::yaw_policy).
  core::YawProfile yaw(const core::YawPolicy& policy) const { return core::YawProfile(trajectory(), policy, yaw0, yaw_end); }
};

struct StageTimes {
  // Summed over worker threads (CPU time per stage), except total_ms.
  double setup_ms = 0;  // the collision stage's creation, before PlanFrame (wall time; filled by the caller)
  double generate_ms = 0, prune_ms = 0, feasibility_ms = 0, collision_ms = 0, perception_ms = 0, select_ms = 0,
         verify_ms = 0;
  // CollisionStage::PrepareVerifier (the Embree mesh), wall time on the worker that ran it: in
  // budget mode concurrently with the search on the other workers.
  double verifier_build_ms = 0;
  double total_ms = 0;  // wall time of the frame
};

// Where the frame's candidates ended: one count per reason code (core::Stage), so that a new
// reason is one enum value, its name (core::ToString) and its counter name (CounterName).
inline constexpr int kStageCount = static_cast<int>(core::Stage::kPadding) + 1;
// The SPEC §9 counter a stage's candidates are counted under: "infeasible" gathers the three
// SPEC §4 reasons; nullptr for kPending and kPadding (not decided, not candidates).
const char* CounterName(core::Stage stage);

struct Counters {
  long long by_stage[kStageCount] = {};  // decided candidates by final stage
  long long pyramids = 0;
  long long batches = 0;
  long long safety_net_rejections = 0;  // chosen candidates that failed the Embree verification
  long long rescued = 0;  // pyramid rejections that the second opinion verified (counted as decided there)
  long long blind_zone_rejections = 0;  // passed the pyramids, but the memory did not clear their part nearer than min_check_depth (counted as colliding)
  long long memory_accepts = 0;  // choices the mesh did not verify and the frame memory cleared on its own
  long long deadline_checks = 0;        // clock checks made by the workers (budget mode)
  // Budget mode's search was stopped by a clock check past its deadline. Budget mode's search
  // has two ways out, the deadline and the caller's cancellation (FrameControl::cancel), and
  // exactly one of deadline_hit and cancelled says which; deterministic mode has no deadline
  // (false), and cancelled only when a cancellation cut its count short.
  bool deadline_hit = false;
  bool cancelled = false;  // the caller's FrameControl::cancel stopped the search
  StageTimes stage_ms;
  double overrun_ms = 0.0;   // how far past the frame budget (FrameBudgetMs) it returned, ≥ 0
  double finalize_ms = 0.0;  // from the end of the search to the return (what the margin covers)

  long long count(core::Stage s) const { return by_stage[static_cast<int>(s)]; }
  // The candidates counted under a SPEC §9 counter name (CounterName).
  long long Named(const char* counter) const;
  // The SPEC §9 counters: generated = pruned + infeasible + colliding + perception_degenerate
  // + evaluated.
  long long generated() const;
  long long pruned() const { return Named("pruned"); }
  // Of pruned: cut short inside the perception cost (kernels::CostCut).
  long long perception_cut() const { return count(core::Stage::kPerceptionCut); }
  long long tilt_limited() const { return count(core::Stage::kTiltLimit); }  // of infeasible: the tilt limit
  long long infeasible() const { return Named("infeasible"); }
  long long colliding() const { return count(core::Stage::kCollision); }
  long long perception_degenerate() const { return count(core::Stage::kPerceptionDegenerate); }
  long long evaluated() const { return count(core::Stage::kEvaluated); }
};

struct FrameResult {
  // empty: no feasible, collision-free, non-degenerate candidate (but see starved)
  std::optional<Choice> best;
  // Every collision-free candidate was perception-degenerate, and best (if any) is the one
  // ranked without perception (config.starved_fallback).
  bool starved = false;
  Counters counters;
  std::vector<CandidateRecord> candidates;  // by id, when FrameInput::record_candidates
};

// Adds c's candidate counts, batches, clock checks and per-stage CPU times into `into`: how the
// workers' counters merge into a frame's, and how a caller totals frames. The per-frame fields
// (pyramids, safety-net rejections, deadline_hit, cancelled, setup, total, overrun, finalize) are left alone.
void AddCounts(Counters* into, const Counters& c);

}  // namespace paplan::scheduler
