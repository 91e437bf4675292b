// The planner across frames: the one object a robot, the CLI, the simulator and the benchmarks
// drive. Configure it once, then hand it each depth frame with the state estimated at its
// capture; it plans the frame (SPEC §7–8) and keeps what lives from frame to frame:
// - the receding-horizon state (the incumbent, RecedingHorizonPlanner in planner.h), which only
//   Step (and Reset, a new flight) change: a caller reads it (incumbent()) and flies it;
// - the collision stage of the last frame (RAPPIDS pyramids + Embree mesh, frame_collision.h),
//   kept until the next frame begins, so a caller can inspect it (last_collision());
// - the frame memory (core/frame_memory.h): the recent depth frames with their poses, which
//   check what the current frame cannot see (nearer than min_check_depth, beside the camera);
// - the Embree mesh storage (kernels::DepthMeshCache): every frame of a flight has the same
//   size, so the safety net's mesh is rebuilt in place instead of allocated;
// - the budget-mode margin (MeasuredMargin), measured over the last frames; the first frame,
//   which allocates the mesh storage, is left out of it.
// The mode follows from the configuration alone (DeterministicMode, frame_planner.h): a fixed
// candidate count plans deterministically, with pyramids published between batches; otherwise
// each frame runs to its budget, counted from the frame's arrival.
//
// Frames: FrameData and the depth image are in the world frame of the caller's estimator; the
// image was taken by frame.camera at frame.state. Times on the caller's clock, s.
//
//   scheduler::PlannerSession session(config, kernels::FastestBackend());
//   for (each depth frame) {
//     auto step = session.Step(data, depth, t);           // receding horizon
//     if (step.ok() && session.incumbent()) fly(session.incumbent()->trajectory());
//   }
//
// Not thread-safe: one caller steps a session (the frame itself runs on TBB workers).
#pragma once

#include <chrono>
#include <memory>
#include <optional>

#include "paplan/core/config.h"
#include "paplan/core/depth_image.h"
#include "paplan/core/status.h"
#include "paplan/kernels/depth_mesh.h"
#include "paplan/kernels/perception_engine.h"
#include "paplan/scheduler/frame_collision.h"
#include "paplan/scheduler/frame_planner.h"
#include "paplan/scheduler/planner.h"

namespace paplan::scheduler {

class PlannerSession {
 public:
  using Clock = std::chrono::steady_clock;

  explicit PlannerSession(const core::PlannerConfig& config, kernels::Backend backend = kernels::Backend::kScalar);
  ~PlannerSession();
  PlannerSession(const PlannerSession&) = delete;
  PlannerSession& operator=(const PlannerSession&) = delete;

  // One receding-horizon step (planner.h) at time t_now, the capture time of the frame. The
  // session's k-th step since construction or Reset() (k from 0) draws its candidates with the
  // seed FrameSeed(config().seed, k) (frame_planner.h); a frame that fails (a bad image) uses no
  // index. So the same frames give the same choices through every entry point.
  // arrival is when the frame reached the planner: budget mode counts its deadline from it.
  // Fails when the image does not fit the camera or the backend cannot run the scene.
  core::Expected<StepResult> Step(const FrameData& frame, const core::DepthImage& depth, double t_now,
                                  Clock::time_point arrival = Clock::now());

  // One search of the frame, with no receding-horizon state (the incumbent is neither read nor
  // changed): `paplan plan`, the demo and the frame benchmark. It draws with config().seed.
  core::Expected<FrameResult> Plan(const FrameData& frame, const core::DepthImage& depth,
                                   Clock::time_point arrival = Clock::now());

  // The configuration, fixed at construction and changed only by Reconfigure.
  const core::PlannerConfig& config() const { return config_; }
  // The one way to change the configuration (e.g. a new k_perc or seed for the next flight):
  // every part takes it from the next frame on, the frame memory's keyframes and drift bound
  // included. The incumbent, the memory's views and the frame index stay (Reset forgets them).
  void Reconfigure(const core::PlannerConfig& config);
  kernels::Backend backend() const { return backend_; }

  const std::optional<Incumbent>& incumbent() const { return planner_.incumbent(); }
  // The state against the incumbent at t (RecedingHorizonPlanner::TrackError): what Step's
  // off-track rule compares with config().off_track_m and off_track_mps.
  std::pair<double, double> TrackError(const core::VehicleState& state, double t) const {
    return planner_.TrackError(state, t);
  }
  // Step's off-track rule: an incumbent, and a state whose TrackError is beyond off_track_m or
  // off_track_mps (docs/safety.md, "Faults in flight").
  bool OffTrack(double error_m, double error_mps) const {
    return planner_.incumbent() && (error_m > config_.off_track_m || error_mps > config_.off_track_mps);
  }
  // A new flight: forgets the incumbent and the frame memory (the next frame places the launch
  // ball) and starts the frame index again at 0; the mesh storage and the margin stay.
  void Reset();
  const core::FrameMemory& memory() const { return memory_; }
  // The budget-mode margin in use (MeasuredMargin).
  double margin_ms() const { return planner_.margin_ms(); }
  // The clock and cancellation flag of every later frame's search (PlanFrame, frame_clock.h);
  // by default the steady clock and none. A caller with a clock of its own passes Step's and
  // Plan's arrival as a reading of it.
  void set_frame_control(const FrameControl& control) { control_ = control; }
  // The collision stage of the last frame, until the next one begins (nullptr before).
  const FrameCollisionStage* last_collision() const { return collision_.get(); }

 private:
  // The frame's planner input and collision stage; fills setup_ms.
  // remember: the frame enters the frame memory, after what the memory holds from before it
  // has been aged by jump_m (FrameMemory::AddJump; the frame itself is in the new estimate's
  // terms).
  core::Expected<FrameInput> BeginFrame(const FrameData& frame, const core::DepthImage& depth, std::uint64_t seed,
                                        double* setup_ms, bool remember, double jump_m);

  core::PlannerConfig config_;
  kernels::Backend backend_;
  RecedingHorizonPlanner planner_;
  core::FrameMemory memory_;
  kernels::DepthMeshCache mesh_cache_;
  std::unique_ptr<FrameCollisionStage> collision_;
  FrameControl control_;
  long long frames_ = 0;     // frames begun
  std::uint64_t steps_ = 0;  // Step's frame index since construction or Reset()
  std::optional<double> last_t_;  // the last planned frame's t (Step)
  bool lost_ = false;             // the last planned frame's estimator was lost
  // How far the memory has been aged (FrameMemory::AddJump) for the incumbent (t_start, id).
  struct Aged {
    double t_start = 0.0;
    std::uint64_t id = 0;
    double m = 0.0;
  } aged_;
};

}  // namespace paplan::scheduler
