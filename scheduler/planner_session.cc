#include "paplan/scheduler/planner_session.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <string>

namespace paplan::scheduler {

PlannerSession::PlannerSession(const core::PlannerConfig& config, kernels::Backend backend)
    : config_(config), backend_(backend), memory_(config.memory_config()) {}

void PlannerSession::Reset() {
  steps_ = 0;
  last_t_.reset();
  lost_ = false;
  planner_.Reset();
  planner_.ForgetDeadEnds();
  memory_.Reset();
}

// The collision stage gives its mesh back to mesh_cache_: destroy it first.
PlannerSession::~PlannerSession() { collision_.reset(); }

void PlannerSession::Reconfigure(const core::PlannerConfig& config) {
  config_ = config;
  memory_.set_config(config_.memory_config());
}

core::Expected<FrameInput> PlannerSession::BeginFrame(const FrameData& frame, const core::DepthImage& depth,
                                                      std::uint64_t seed, double* setup_ms, bool remember,
                                                      double jump_m) {
  collision_.reset();  // the last frame's mesh goes back to the cache before this frame's build
  FrameInput in;
  static_cast<FrameData&>(in) = frame;
  in.config = config_;
  in.config.seed = seed;
  const auto t0 = Clock::now();
  // Create checks the image against the camera before the frame enters the memory; the stage
  // reads the memory only when it checks trajectories.
  auto stage = FrameCollisionStage::Create(depth, frame.camera, frame.state, config_, &mesh_cache_, &memory_);
  if (!stage.ok()) return stage.status();
  collision_ = std::move(stage).value();
  if (remember) {
    memory_.AddJump(jump_m);  // what came before this frame, not the frame itself
    memory_.Add(depth, frame.camera, collision_->R_WC(), collision_->t_WC());
  }
  in.odometer = memory_.odometer();
  ++frames_;
  *setup_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  return in;
}

namespace {
// The shortest text that reads back as t.
std::string Seconds(double t) {
  char buf[32];
  const auto end = std::to_chars(buf, buf + sizeof buf, t).ptr;
  return std::string(buf, end);
}
}  // namespace

core::Expected<StepResult> PlannerSession::Step(const FrameData& frame, const core::DepthImage& depth, double t_now,
                                                Clock::time_point arrival) {
  if (!std::isfinite(t_now)) return core::Status::InvalidArgument("t: must be finite");
  FrameFaults faults;
  // Time must go forwards: a duplicate or an older stamp is not planned, and changes nothing.
  if (last_t_ && !(t_now > *last_t_)) {
    StepResult rejected;
    rejected.status = StepStatus::kRejected;
    rejected.faults.reject_reason = "t: " + Seconds(t_now) + " s is " + (t_now == *last_t_ ? "the same as" : "before") +
                                    " the last planned frame's " + Seconds(*last_t_) + " s";
    return rejected;
  }
  if (last_t_) {
    faults.gap_s = t_now - *last_t_;
    faults.gap = faults.gap_s > config_.frame_gap_s;
  }
  faults.vio_lost = frame.vio_lost || (std::isfinite(frame.position_std_m) && frame.position_std_m > config_.vio_max_std_m);
  // A blind frame (too few valid pixels) clears nothing itself: its holes are obstacles.
  faults.depth_valid = depth.valid_fraction();
  faults.depth_blind = faults.depth_valid < config_.min_valid_depth;
  std::optional<core::DepthImage> occupied;
  if (faults.depth_blind && depth.policy().invalid != core::InvalidDepthPolicy::kOccupied) {
    core::DepthPolicy policy = depth.policy();
    policy.invalid = core::InvalidDepthPolicy::kOccupied;
    policy.invalid_depth_m = config_.depth.invalid_depth_m;
    occupied = depth.WithPolicy(policy);
  }
  const core::DepthImage& image = occupied ? *occupied : depth;

  // Off the incumbent (a gust, a tracking error, a jump of the estimate): its rest is no longer
  // the vehicle's future, and is re-planned from the state below. A jump in position ages what
  // the memory holds from before this frame; so does a loss of the estimator, past every
  // margin, once it is back (what was remembered before it is in the old estimate's terms).
  double jump_m = 0.0;
  if (!faults.vio_lost) {
    const auto [error_m, error_mps] = planner_.TrackError(frame.state, t_now);
    faults.track_error_m = error_m;
    faults.track_error_mps = error_mps;
    faults.off_track = OffTrack(error_m, error_mps);
    // Aged once per incumbent: a vehicle that stays off the same incumbent for several frames
    // ages the memory by the growth of its error, not by the error again each frame.
    const Incumbent* inc = planner_.incumbent() ? &*planner_.incumbent() : nullptr;
    if (inc && (inc->t_start != aged_.t_start || inc->choice.id != aged_.id)) aged_ = {inc->t_start, inc->choice.id, 0.0};
    if (faults.off_track && error_m > config_.off_track_m && error_m > aged_.m) {
      jump_m = error_m - aged_.m;
      aged_.m = error_m;
    }
    if (lost_) jump_m = std::max(jump_m, config_.radius_plan);
  }

  double setup_ms = 0.0;
  // Frame k of the session draws its candidates from FrameSeed(seed, k), whoever steps it.
  // A frame of a lost estimator is not remembered: its pose is not to be trusted.
  auto in = BeginFrame(frame, image, FrameSeed(config_.seed, steps_), &setup_ms, !faults.vio_lost, jump_m);
  if (!in.ok()) return in.status();
  ++steps_;
  last_t_ = t_now;
  lost_ = faults.vio_lost;
  core::Expected<StepResult> step = core::Status::Internal("");
  if (faults.vio_lost) {
    step = planner_.Hold(*in, t_now, *collision_, backend_);
  } else {
    const std::optional<Incumbent> before = planner_.incumbent();
    // Off in position alone, the vehicle cannot have been pushed (a push goes through the
    // velocity): the estimate jumped, and the translated rest is the incumbent's own path.
    const bool jumped_only = faults.track_error_mps <= config_.off_track_mps;
    if (faults.off_track) planner_.Rebase(*in, t_now, jumped_only);
    step = planner_.Step(*in, t_now, *collision_, backend_, arrival, control_);
    if (step.ok() && faults.off_track && !step->switched) {
      if (!step->incumbent_clear && faults.track_error_mps > config_.off_track_mps) {
        // Pushed (its velocity is off) and nothing verified from the state: no candidate, no
        // stop, and the re-planned rest does not clear. Never fly what no frame cleared: the
        // vehicle keeps the incumbent it was flying, which was cleared when chosen, and its
        // controller takes it back to it.
        if (before) planner_.SetIncumbent(*before);
      } else if (planner_.incumbent()) {
        // The re-planned rest: cleared on this frame, or, off in position alone (a jump of the
        // estimate), the incumbent's rest translated into the new estimate's terms (Rebase),
        // whose certificate is the incumbent's with the jump added to its drift.
        step->switched = true;  // the re-planned rest, cleared on this frame, is what to fly now
        step->rebased = true;
      }
    }
  }
  if (frames_ == 1) planner_.ResetMargin();  // the cold frame says nothing about the next ones
  // The trajectory now flown was cleared on this frame: keep its balls (core/frame_memory.h,
  // "Cleared balls"). So is the incumbent's rest when it passed again: its balls are renewed at
  // this frame's drift.
  if (step.ok() && config_.memory.keep_cleared && planner_.incumbent() &&
      (step->switched || step->incumbent_verified)) {
    const core::Trajectory traj = step->switched ? planner_.incumbent()->trajectory() : step->incumbent_rest->trajectory();
    memory_.AddCleared(memory_.SamplesFreeInViews(traj, config_.radius_plan), config_.radius_plan);
  }
  if (step.ok()) {
    step->frame.counters.stage_ms.setup_ms = setup_ms;
    faults.starved = step->frame.starved;
    step->faults = faults;
  }
  return step;
}

core::Expected<FrameResult> PlannerSession::Plan(const FrameData& frame, const core::DepthImage& depth,
                                                 Clock::time_point arrival) {
  double setup_ms = 0.0;
  auto in = BeginFrame(frame, depth, config_.seed, &setup_ms, true, 0.0);
  if (!in.ok()) return in.status();
  auto r = PlanFrame(*in, *collision_, backend_, arrival, planner_.margin_ms(), control_);
  if (!r.ok()) return r.status();
  r->counters.stage_ms.setup_ms = setup_ms;
  if (!DeterministicMode(config_) && frames_ > 1) planner_.ObserveFrame(r->counters);
  return r;
}

}  // namespace paplan::scheduler
