#include "paplan/scheduler/planner_session.h"

namespace paplan::scheduler {

PlannerSession::PlannerSession(const core::PlannerConfig& config, kernels::Backend backend)
    : config_(config), backend_(backend), memory_(config.memory_config()) {}

void PlannerSession::Reset() {
  steps_ = 0;
  planner_.Reset();
  planner_.ForgetDeadEnds();
  memory_.Reset();
}

// The collision stage gives its mesh back to mesh_cache_: destroy it first.
PlannerSession::~PlannerSession() { collision_.reset(); }

core::Expected<FrameInput> PlannerSession::BeginFrame(const FrameData& frame, const core::DepthImage& depth,
                                                      std::uint64_t seed, double* setup_ms) {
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
  memory_.Add(depth, frame.camera, collision_->R_WC(), collision_->t_WC());
  in.odometer = memory_.odometer();
  ++frames_;
  *setup_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  return in;
}

core::Expected<StepResult> PlannerSession::Step(const FrameData& frame, const core::DepthImage& depth, double t_now,
                                                Clock::time_point arrival) {
  double setup_ms = 0.0;
  // Frame k of the session draws its candidates from FrameSeed(seed, k), whoever steps it.
  auto in = BeginFrame(frame, depth, FrameSeed(config_.seed, steps_), &setup_ms);
  if (!in.ok()) return in.status();
  ++steps_;
  auto step = planner_.Step(*in, t_now, *collision_, backend_, arrival);
  if (frames_ == 1) planner_.ResetMargin();  // the cold frame says nothing about the next ones
  // The trajectory now flown was cleared on this frame: keep its balls (core/frame_memory.h,
  // "Cleared balls"). So is the incumbent's rest when it passed again: its balls are renewed at
  // this frame's drift.
  if (step.ok() && config_.memory.keep_cleared && planner_.incumbent() &&
      (step->switched || step->incumbent_verified)) {
    const core::Trajectory traj = step->switched ? planner_.incumbent()->trajectory() : step->incumbent_rest->trajectory();
    memory_.AddCleared(memory_.SamplesFreeInViews(traj, config_.radius_plan), config_.radius_plan);
  }
  if (step.ok()) step->frame.counters.stage_ms.setup_ms = setup_ms;
  return step;
}

core::Expected<FrameResult> PlannerSession::Plan(const FrameData& frame, const core::DepthImage& depth,
                                                 Clock::time_point arrival) {
  double setup_ms = 0.0;
  auto in = BeginFrame(frame, depth, config_.seed, &setup_ms);
  if (!in.ok()) return in.status();
  auto r = PlanFrame(*in, *collision_, backend_, arrival, planner_.margin_ms());
  if (!r.ok()) return r.status();
  r->counters.stage_ms.setup_ms = setup_ms;
  if (!DeterministicMode(config_) && frames_ > 1) planner_.ObserveFrame(r->counters);
  return r;
}

}  // namespace paplan::scheduler
