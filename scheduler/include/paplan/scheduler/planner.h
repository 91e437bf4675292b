// The receding-horizon planner (SPEC §7): one Step per depth frame.
//
// Each step (1) detects the goal (within goal_tolerance), (2) re-evaluates the incumbent, the
// rest of the trajectory being followed, from the current time on the new frame's pyramids and
// features, its blind zone (nearer than min_check_depth) on the frame memory, or, when the
// current view does not hold it, on the frame memory alone (core/frame_memory.h); (3) finds
// the way to stop it holds this frame: the gentlest stopping trajectory from the current state
// (StopCandidate, the longest of kStopDurations) that passes feasibility and the same check;
// (4) plans the frame and switches only to a strictly lower c_tot. (5) If no candidate is free
// and the incumbent's rest is no longer feasible and cleared, it brakes — switches to the held
// stop and reports kBraking — when the frame measures an obstacle on the rest
// (CollisionStage::SeesObstacle) or when the drift bound since the rest was cleared
// (memory.drift_per_m × the path flown since) has used up the margin radius_plan −
// radius_true; otherwise the space it was cleared in is still free and it is kept. Only when no stop passes either does it keep following the incumbent,
// which ends at rest and was cleared when it was chosen (recursive feasibility), and report
// kNoSolution. (6) At rest with nothing free and nothing left to follow, it takes a way out:
// turning in place (yaw_mode aware), backing off from the goal's direction, stepping aside,
// going back along the flown path or climbing, cleared like a stop (way_out); not one it took
// from the same place before, and the place becomes a dead end that the frame's costs avoid
// (FrameInput::dead_ends). The argument for these rules is in docs/safety.md ("Safety of the
// receding horizon").
//
// Times are seconds on the caller's clock (e.g. simulation time). The rest of a min-jerk
// trajectory to rest is itself the min-jerk trajectory from the current state to the same end
// point in the remaining time (Bellman), so the incumbent is re-evaluated as a candidate.
#pragma once

#include <chrono>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "paplan/core/yaw_policy.h"
#include "paplan/scheduler/frame_planner.h"

namespace paplan::scheduler {

// kRejected: the frame was not planned (FrameFaults::reject_reason says why; a stamp not after
// the last planned frame's); the session is as before it. kHolding: the estimator is lost
// (FrameFaults::vio_lost): no search, the gentlest verified stop when one clears.
enum class StepStatus { kOk, kNoSolution, kGoalReached, kBraking, kRejected, kHolding };
const char* ToString(StepStatus s);

struct Incumbent {
  Choice choice;         // the trajectory as planned, from its own start
  double t_start = 0.0;  // caller time at which it started
  double odometer = 0.0; // FrameInput::odometer on the frame that cleared it
  // Whether a frame cleared it: false for a rest re-planned from an off-track state (Rebase)
  // until a frame verifies it; an uncleared rest holds no certificate (Step's rule 5).
  bool cleared = true;
  core::Trajectory trajectory() const { return choice.trajectory(); }
};

// What PlannerSession::Step noticed about a frame's input, and did (docs/safety.md,
// "Faults in flight").
struct FrameFaults {
  std::string reject_reason;     // kRejected: why ("t: ..."), else empty
  double gap_s = 0.0;            // since the last planned frame; 0 for the first
  bool gap = false;              // gap_s > config.frame_gap_s: frames were missed
  double track_error_m = 0.0;    // ‖p − incumbent(t)‖, 0 without an incumbent
  double track_error_mps = 0.0;  // ‖v − incumbent'(t)‖
  bool off_track = false;        // beyond off_track_m / off_track_mps: the rest was re-planned from the state
  bool vio_lost = false;         // FrameData::vio_lost, or position_std_m > vio_max_std_m: hold
  double depth_valid = 1.0;      // the fraction of valid depth pixels
  bool depth_blind = false;      // depth_valid < min_valid_depth: invalid pixels taken as occupied
  bool starved = false;          // FrameResult::starved
  bool any() const { return !reject_reason.empty() || gap || off_track || vio_lost || depth_blind || starved; }
};

struct StepResult {
  StepStatus status = StepStatus::kOk;
  // The incumbent changed: a new candidate, a stop, a way out or the rest re-planned from an
  // off-track state. Fly the new incumbent.
  bool switched = false;
  bool incumbent_verified = false;          // the incumbent's rest passed every stage on this frame
  bool incumbent_clear = false;             // the rest is feasible and cleared (its perception may be degenerate)
  bool incumbent_remembered = false;        // ... cleared on the frame memory alone (it left the checked view)
  bool obstacle_seen = false;               // the frame measures an obstacle on the rest (evidence against it)
  bool certificate_held = false;            // not cleared, but the drift since it was cleared is within the margin
  bool way_out = false;                     // at rest with nothing free: it took a way out (a turn in place, backing off, a step aside, back along the flown path, a climb)
  bool rebased = false;                     // switched only to the rest re-planned from an off-track state
  std::optional<Choice> incumbent_rest;     // the incumbent's rest with its costs on this frame
  std::optional<Choice> stop;               // the gentlest verified stop from the frame's state (none: no stop clears)
  FrameResult frame;                        // the frame's search
  FrameFaults faults;                       // what the session noticed about the frame's input
};

// The stopping trajectory of duration T from (p0, v0, a0): the min-jerk trajectory to rest whose
// end point is left free, p0 + v0 T/2 + a0 T²/12 (the end point that minimises the jerk
// integral among all trajectories to rest after T; docs/scheduler.md derives it).
Choice StopCandidate(const core::VehicleState& state, double yaw, double T);
// Below this speed (m/s) a vehicle with nothing free and nothing left to follow takes a way
// out (PlannerConfig::way_out).
inline constexpr double kWayOutSpeed = 0.3;
// A way out already taken from within this distance (m) of where the vehicle rests is not taken
// again, and it becomes a dead end (FrameInput::dead_ends).
inline constexpr double kWayOutSamePlace = 0.3;
// The stop durations tried, s; the longest (gentlest) verified one is taken.
inline constexpr double kStopDurations[] = {0.3, 0.4, 0.5, 0.65, 0.8, 1.0, 1.25, 1.5, 2.0, 2.5, 3.0, 4.0};

class RecedingHorizonPlanner {
 public:
  // in.state must be the vehicle's state at time t_now.
  // start is when the frame's depth image arrived (budget mode counts its deadline from it), a
  // reading of control's clock (none: now, at the call); control is PlanFrame's.
  core::Expected<StepResult> Step(const FrameInput& in, double t_now, CollisionStage& collision,
                                  kernels::Backend backend = kernels::Backend::kScalar,
                                  std::optional<FrameClock::time_point> start = std::nullopt,
                                  const FrameControl& control = {});

  // Stop and hold (the estimator is lost, FrameFaults::vio_lost): no search and no way out;
  // the gentlest stop from in.state that clears on the frame and the memory (VerifiedStop)
  // becomes the incumbent, status kHolding. With none, the incumbent is kept (it ends at rest).
  core::Expected<StepResult> Hold(const FrameInput& in, double t_now, CollisionStage& collision,
                                  kernels::Backend backend = kernels::Backend::kScalar);

  // The state against the incumbent at t_now (after its end: its end point, at rest):
  // {‖p − p_inc‖, ‖v − v_inc‖}; {0, 0} without an incumbent.
  std::pair<double, double> TrackError(const core::VehicleState& state, double t_now) const;
  // The state is off the incumbent (PlannerSession's off-track rule): its rest is re-planned
  // from in.state at t_now, to its end point moved by the position error (translated with the
  // vehicle) and the same end yaw, in the time it had left, with the yaw rate and acceleration
  // being flown. With same_path (the state is off in position alone: a jump of the estimate,
  // which is the incumbent's own path in the new estimate's terms) it keeps the incumbent's
  // certificate (cleared, odometer); otherwise it is uncleared until a frame verifies it. An
  // incumbent that has ended is dropped: the vehicle follows nothing.
  void Rebase(const FrameInput& in, double t_now, bool same_path);

  const std::optional<Incumbent>& incumbent() const { return incumbent_; }
  void Reset() { incumbent_.reset(); }
  // Replaces the incumbent, e.g. with the rest of the trajectory a vehicle is actually flying.
  void SetIncumbent(const Incumbent& incumbent) { incumbent_ = incumbent; }
  // The budget-mode margin in use (MeasuredMargin: measured, not assumed).
  double margin_ms() const { return margin_.ms(); }
  // Counts a frame planned outside Step (PlannerSession::Plan) in the measured margin.
  void ObserveFrame(const Counters& c) { margin_.Observe(c.finalize_ms); }
  // Forgets the frames observed so far (the cold first frame, which allocates the mesh).
  void ResetMargin() { margin_ = MeasuredMargin(); }
  static constexpr int kMarginWindow = MeasuredMargin::kWindow;
  // The dead ends (where way outs were taken) and the way outs taken there: a new flight
  // forgets them (PlannerSession::Reset).
  void ForgetDeadEnds() { way_outs_.clear(); }
  // Where way outs were taken, one point per dead end (each kDeadEndRadius from the others).
  std::vector<core::Vec3> dead_ends() const;

 private:
  // Step's named steps (planner.cc). The incumbent's yaw profile under yaw_mode aware.
  std::optional<core::YawProfile> IncumbentYaw(const FrameInput& in) const;
  // The frame with the incumbent's yaw rate and acceleration and the dead ends, copied into
  // *adjusted only when one of them applies; the frame itself otherwise.
  const FrameInput& WithIncumbentState(const FrameInput& frame_in, double t_now,
                                       const std::optional<core::YawProfile>& incumbent_yaw,
                                       std::optional<FrameInput>* adjusted) const;
  // Rule 2: the incumbent's rest from t_now, re-evaluated and cleared on this frame
  // (StepResult::incumbent_rest, incumbent_verified, incumbent_clear, incumbent_remembered).
  // engine: the frame's perception engine, shared with TakeWayOut (EvaluateOne).
  core::Status RecheckRest(const FrameInput& in, double t_now, const std::optional<core::YawProfile>& incumbent_yaw,
                           CollisionStage& collision, kernels::Backend backend, FrameEngine* engine,
                           StepResult* r) const;
  // Rule 4: switches to the frame's best when it beats the verified rest (or the rest failed).
  // True when there is something to fly (a candidate or the verified rest): Step ends there.
  bool Adopt(const FrameInput& in, double t_now, StepResult* r);
  // Rules 5 and 6: brakes onto the held stop unless the rest's certificate holds; else keeps it.
  void BrakeOrKeep(const FrameInput& in, double t_now, CollisionStage& collision, StepResult* r);
  // Rule 7: at rest with nothing to follow, the first way out that clears.
  core::Status TakeWayOut(const FrameInput& in, double t_now, CollisionStage& collision, kernels::Backend backend,
                          FrameEngine* engine, StepResult* r);

  std::optional<Incumbent> incumbent_;
  MeasuredMargin margin_;
  struct WayOutTaken {
    core::Vec3 p;  // where the vehicle rested
    int kind;      // which of the way outs (WayOut's keys)
  };
  std::vector<WayOutTaken> way_outs_;  // the last kMaxWayOuts
  static constexpr std::size_t kMaxWayOuts = 256;
};

}  // namespace paplan::scheduler
