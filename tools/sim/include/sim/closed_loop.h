// The closed-loop driver (docs/simulator.md, "The loop"): sensors → VIO → planner → vehicle,
// at the depth camera's frame rate, with the per-run metrics and their summary.
//
// Per frame k (t_k = k / depth.rate_hz):
//  1. The feature sensor observes the landmarks at the TRUE pose and motion; the IMU gives the
//     relative motion since the previous frame; the VIO estimates the pose (vio.h).
//  2. The run ends when the VIO has failed (vio_failure), when the ESTIMATE is within
//     goal_tolerance_m of the goal (goal_reached; the paper's vehicle also decides from its
//     VIO), when the vehicle has stood still for stall_s (stalled: the planner found nothing
//     better than staying at rest), or after max_duration_s (timeout).
//  3. The depth camera renders at the true pose; the planner gets a PlanRequest that holds only
//     what the real system has: the depth image, the VIO's estimated state and its landmarks,
//     the goal and the rest of the trajectory being flown (the incumbent), all in the VIO's
//     frame. It is called at every depth frame and answers instantly (no latency is modelled).
//  4. A new trajectory (PlanResult::ok) is handed to the vehicle (vehicle.h); otherwise the
//     vehicle keeps flying the incumbent, which ends at rest. The frame counts by PlanOutcome.
//     With latency_frames = L > 0 the planner's answer takes L frame periods: the trajectory
//     planned from frame k's estimate becomes the vehicle's reference at t_{k+L}, joined where
//     its time stamp says (Γ(L/rate) at t_{k+L}, as a controller follows a time-stamped plan),
//     mapped into the true world by the yaw offset of frame k; meanwhile the vehicle flies the
//     previous plan.
//  5. The vehicle moves to t_{k+1} in `substeps` steps. At each step the true position is
//     checked against the analytic world: World::Distance(p) <= radius_true_m is a collision
//     and ends the run.
// In closed_loop.cc each step is one method of the run's Flight: Sense (1), Record (the
// frame's record and its metrics), Ends (2), Request (3), Plan (4) and FlyToNextFrame (5).
// Faults (SimOptions::faults, sim/faults.h; docs/fault_injection.md): the run's
// FaultInjector draws frame k's faults before step 1. In 1, `starve` cuts the observed features
// to its `keep`, `vio_reset` has the VIO dead-reckon (lost, not failing) and then re-initialise,
// `vio_jump` shifts the VIO's estimate and map; in 3, `depth_blind` invalidates pixels before
// the depth policy; in 4, `depth_drop` skips the planner (plan_status "dropped"), `latency`
// delays the frame's plan by its frames (joined by time stamp, as latency_frames, which it adds
// to) and keeps the planner busy until then (plan_status "busy"); after 4, `gust` pushes the
// vehicle; `wind` blows from the start. FrameRecord::injected names what acted at the frame.
// Seeds: run i draws everything from DeriveSeed(seed, i): sensor noise, IMU noise, depth noise
// per frame, the planner's seed (from which the planner's session derives each frame's,
// scheduler::FrameSeed) and, only with faults, the faults. The same options and planner give
// bit-identical metrics; without faults nothing is drawn for them, so the flights are those of
// a simulator without fault injection.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "paplan/core/candidate_sampler.h"
#include "paplan/core/depth_image.h"
#include "paplan/core/trajectory.h"
#include "paplan/core/yaw_policy.h"
#include "sim/depth_camera.h"
#include "sim/faults.h"
#include "sim/feature_sensor.h"
#include "sim/vehicle.h"
#include "sim/vio.h"
#include "sim/world.h"

namespace paplan::sim {

// --- the planner interface ------------------------------------------------------------------

// Everything the planner may know at one depth frame. Frames: the VIO's world frame (which is
// the true world frame at the start, but drifts from it); the depth image is in the depth
// camera's frame at the vehicle's current pose, which the planner knows only as estimated_state.
struct PlanRequest {
  int frame = 0;
  double time_s = 0.0;
  core::DepthImage depth;            // SPEC §5 policy applied (SimOptions::depth_policy)
  core::Camera depth_camera;         // intrinsics and mount of the depth image
  core::Camera vio_camera;           // the VIO camera: intrinsics, mount, exposure, σ_n (SPEC §6)
  core::VehicleState estimated_state;  // p, v, a, R_WB from the VIO
  double estimated_yaw = 0.0;        // ψ of estimated_state.R_WB (SPEC §3, core::YawOfAttitude), rad
  Vec3 goal = Vec3::Zero();
  std::vector<Vec3> vio_landmarks;   // the VIO's map: its own triangulations, not the truth
  double k_perc = 100.0;             // 100: perception-aware, 0: agnostic (SPEC §7)
  double yaw_hold_radius = 0.3;      // m (SPEC §3); the vehicle yaws by this rule
  core::YawMode yaw_mode = core::YawMode::kFaceGoal;  // the yaw rule planned and flown (core/yaw_policy.h)
  std::uint64_t seed = 0;            // the planner's seed for this flight (the same every frame)
  // The estimator's health: vio_lost when the VIO says it is lost (VioStatus::kLost: too few
  // PnP inliers, or re-initialising after an injected vio_reset; its pose is then the IMU's
  // prediction alone); position_std_m, the mean of its pos_std (m, SPEC §6, the frame's
  // FrameRecord::pos_std_m) when it has one, else NaN.
  bool vio_lost = false;
  double position_std_m = std::numeric_limits<double>::quiet_NaN();
};

struct PlanResult {
  bool ok = false;              // true: fly `trajectory`; false: keep flying the incumbent
  core::Trajectory trajectory;  // from estimated_state at time_s, in the VIO's frame
  // Under yaw_mode aware (core/yaw_policy.h): the end yaw the trajectory turns to, in the VIO's
  // frame, and the yaw's rate and acceleration at its start; the end is NaN under the other rules.
  AwareYaw yaw;
  std::string status;           // "ok", "kept", "braking", "no_solution", ...; see PlanOutcome
  // What the planner noticed about the frame and did about it (its fault responses, e.g.
  // "gap+off_track"); "" for none. Recorded, never read by the simulator.
  std::string response;
};

using PlannerFn = std::function<PlanResult(const PlanRequest&)>;

// What one frame's PlanResult did, counted per run (RunMetrics) and over the runs (SimSummary):
//   kNewPlan        ok, status "ok" or "": the planner switched to a new candidate
//   kBraking        ok, status "braking": a verified stopping trajectory
//   kIncumbentKept  not ok, status "kept": the incumbent passed its re-check and stayed best
//   kNoSolution     not ok, status "no_solution" or "": nothing passed; the incumbent is flown
//   kOther          any other pair, e.g. the planner's "goal_reached"
enum class PlanOutcome { kNewPlan, kBraking, kIncumbentKept, kNoSolution, kOther };
PlanOutcome OutcomeOf(const PlanResult& r);
const char* ToString(PlanOutcome o);

// --- options ----------------------------------------------------------------------------------

struct SimOptions {
  std::string world = "indoor";
  std::uint64_t world_seed = 1;  // landmark placement and random forests
  std::string planner = "aware";  // a label for reports
  double k_perc = 100.0;
  int runs = 1;
  std::uint64_t seed = 1;
  double max_duration_s = 60.0;
  int substeps = 10;              // vehicle and collision steps per frame
  // The mission's "user-defined threshold" (paper §IV), SPEC §10's goal tolerance. The
  // planner reaches it because it adds candidates that end at the goal once the goal is within
  // the sampling depth (planner.goal_candidates); RAPPIDS's sampled end points alone stop about
  // 0.75 m short.
  double goal_tolerance_m = 0.3;
  // A run whose vehicle has been at rest (true speed < stall_speed_m_s and body rate
  // < stall_turn_rad_s: turning in place is not resting) for stall_s after it first moved, or
  // from the start, ends as `stalled`; its flight metrics stop where the rest began, so a hover
  // does not dilute the speed and the angular velocity. 0: never.
  double stall_s = 2.0;
  double stall_speed_m_s = 0.02;
  double stall_turn_rad_s = 0.1;
  double radius_true_m = 0.26;    // SPEC §10
  double yaw_hold_radius_m = 0.3;
  // Planning latency in frame periods (step 4 above): 0, the default, applies each plan at the
  // frame it was planned at.
  int latency_frames = 0;
  // The yaw rule (core/yaw_policy.h) the planner is asked to plan with and the vehicle flies:
  // kFaceGoal (SPEC §3) or kFaceVelocity, with yaw_hold_radius_m and the rule's default
  // minimum speed.
  core::YawMode yaw_mode = core::YawMode::kFaceGoal;
  DepthCameraOptions depth;       // its rate_hz is the frame rate of the loop
  // Invalid pixels (sky, range limits, drop-outs) under the planner's policy: `paplan sim` and
  // Python's paplan.sim set it from planner.invalid_depth. Here max_range (obstacles at
  // max_range_m, SPEC §5's "for sky and long range"), the flight profile's: the paper profile's
  // `occupied` puts a wall at 0.5 m on every sky pixel and every drop-out.
  core::DepthPolicy depth_policy = {core::InvalidDepthPolicy::kMaxRange, 0.5, 20.0};
  FeatureSensorOptions features;  // features.camera.exposure_s is the light level
  VioOptions vio;                 // vio.imu is also the noise SimulateImu draws
  // The VIO's map: false (the default) triangulates it from the estimated poses; true gives the
  // VIO the world's landmarks exactly (Vio::SetKnownMap), an oracle that separates the error of
  // localisation from the drift through the map.
  bool vio_known_map = false;
  VehicleOptions vehicle;
  // Injected faults (sim/faults.h); none by default.
  FaultSpec faults;

  Status Validate() const;
};

// The defaults for a world: its light level (World::default_exposure_s) and name.
SimOptions DefaultSimOptions(const World& world);

// --- results ----------------------------------------------------------------------------------

enum class EndReason { kGoal, kCollision, kVioFailure, kStalled, kTimeout };
const char* ToString(EndReason r);

struct FrameRecord {
  double t = 0.0;
  Vec3 p_true = Vec3::Zero(), p_est = Vec3::Zero();
  Mat3 R_true = Mat3::Identity(), R_est = Mat3::Identity();  // R_WB, true and estimated
  double yaw_true = 0.0, yaw_est = 0.0;  // ψ (SPEC §3) of the true and the estimated attitude
  int features_in_fov = 0;     // features the VIO camera observed this frame
  int tracked = 0;             // PnP inliers
  int map_size = 0;
  bool has_pos_std = false;
  double pos_std_m = 0.0;      // mean of the three pos_std axes (SPEC §6, N = 1)
  Vec3 omega = Vec3::Zero();   // true body rates ω_B, rad/s
  double angular_velocity = 0.0;  // ‖ω‖ true, rad/s
  double speed = 0.0;          // ‖v‖ true, m/s
  double path_length_m = 0.0;  // true path flown before this frame (substep sum, as RunMetrics)
  VioStatus vio = VioStatus::kTracking;
  // What the planner answered; "" on the last frame (not called); "dropped" when an injected
  // depth_drop lost the frame's depth image and "busy" when the planner was still on a late
  // (injected latency) plan: the planner was not called either.
  std::string plan_status;
  std::string injected;        // the faults that acted at this frame, "depth_drop+gust" (FaultNames); "" none
  std::string response;        // PlanResult::response; "" when the planner was not called
};

// Frames by PlanOutcome.
struct PlanCounts {
  int new_plan = 0;
  int braking = 0;
  int incumbent_kept = 0;
  int no_solution = 0;
  int other = 0;
  void Add(PlanOutcome o);
  PlanCounts& operator+=(const PlanCounts& c);
  int total() const { return new_plan + braking + incumbent_kept + no_solution + other; }
};

// The per-run metrics (docs/simulator.md defines each one).
struct RunMetrics {
  int run = 0;
  std::uint64_t seed = 0;
  double final_pos_error_m = 0.0;            // ‖p̂ − p‖ at the last frame
  double rms_pos_error_m = 0.0;              // root mean square of ‖p̂ − p‖ over the frames
  double mean_pos_std_m = 0.0;               // over frames with a pos_std; NaN if none
  double mean_angular_velocity_rad_s = 0.0;  // time average of ‖ω‖ over the flight
  double mean_features_in_fov = 0.0;         // over frames
  double mean_speed_m_s = 0.0;               // path length / flight time
  bool vio_failure = false;
  bool collision = false;
  bool goal_reached = false;
  EndReason end_reason = EndReason::kTimeout;
  double flight_time_s = 0.0;          // up to the end, or to where a stall's rest began
  double path_length_m = 0.0;
  double final_goal_distance_m = 0.0;  // true ‖p − goal‖ at the last frame
  double min_clearance_m = 0.0;  // smallest World::Distance along the flight
  double max_pos_error_m = 0.0;
  int frames = 0;
  int lost_frames = 0;
  // The frames at which the planner was called, by PlanOutcome (with unplanned_frames they add
  // up to frames − 1, or to frames when the run ended in a collision on the way to the next
  // frame).
  PlanCounts plans;
  int unplanned_frames = 0;  // frames "dropped" or "busy" (injected faults): the planner was not called
  FaultCounts injected;      // the frames at which each fault class acted
};

struct RunResult {
  RunMetrics metrics;
  std::vector<FrameRecord> frames;
};

// Means over the runs WITHOUT a VIO failure (as the paper excludes its diverged flights);
// NaN when there are none. The counts are over all runs.
struct SimSummary {
  int runs = 0;
  int runs_in_means = 0;
  double mean_final_pos_error_m = 0.0;
  double mean_rms_pos_error_m = 0.0;
  double mean_pos_std_m = 0.0;
  double mean_angular_velocity_rad_s = 0.0;
  double mean_features_in_fov = 0.0;
  double mean_speed_m_s = 0.0;
  int vio_failures = 0;
  int collisions = 0;
  int goal_reached = 0;
  int stalled = 0;
  double mean_final_goal_distance_m = 0.0;  // over the runs in the means
  PlanCounts plans;                         // over all runs
  int unplanned_frames = 0;                 // over all runs
  FaultCounts injected;                     // over all runs
};

struct SimResult {
  SimOptions options;
  std::vector<RunResult> runs;
  SimSummary summary;
};

SimSummary Summarize(const std::vector<RunResult>& runs);

// One closed-loop flight (run index i of options.runs). An exception from the planner, or a
// planner trajectory that does not start at the estimate, is an Internal error.
Expected<RunResult> RunOnce(const World& world, const SimOptions& options, const PlannerFn& planner, int run);

using ProgressFn = std::function<void(const std::string& line)>;

// options.runs flights. progress (if set) gets one line per finished run.
Expected<SimResult> RunSimulation(const World& world, const SimOptions& options, const PlannerFn& planner,
                                  const ProgressFn& progress = {});
// The same in MakeWorld(options.world, options.world_seed).
Expected<SimResult> RunSimulation(const SimOptions& options, const PlannerFn& planner,
                                  const ProgressFn& progress = {});

}  // namespace paplan::sim
