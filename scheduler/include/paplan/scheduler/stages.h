// The collision stage of the frame pipeline (SPEC §7–8), as an interface.
//
// The scheduler owns ordering, batching, pruning, parallelism and selection; the collision
// checker of one depth frame (RAPPIDS pyramids, verified by Embree) plugs in behind this
// interface, and so do the analytic stand-ins that the scheduler's own tests use. The
// perception stage is kernels::PerceptionEngine, one per worker thread.
#pragma once

#include <cstdint>

#include "paplan/core/frame_memory.h"
#include "paplan/core/trajectory.h"

namespace paplan::scheduler {

// Collision against one depth frame. IsFree and Verify may be called from several threads at
// once. In deterministic mode a stage whose verdicts can depend on thread timing (a lazily
// built set that publishes new pyramids at once) is called in candidate order from one
// thread; a stage that reports DeterministicInParallel() (new pyramids stay private until
// EndBatch) is called in parallel, and EndBatch() runs between batches.
class CollisionStage {
 public:
  virtual ~CollisionStage() = default;
  // Whether the world-frame trajectory stays in free space (the exact pyramid test, and the
  // blind zone on the frame memory). tag is the candidate index.
  virtual bool IsFree(const core::Trajectory& traj, std::uint64_t tag = 0) = 0;
  virtual bool DeterministicInParallel() const { return false; }
  virtual void EndBatch() {}
  // The independent verification of a chosen trajectory (Embree); true when verified free.
  virtual bool Verify(const core::Trajectory& traj) = 0;
  // Work that Verify needs and the search does not (building the Embree mesh). PlanFrame calls
  // it once per frame inside the frame's time: in budget mode on one worker while the others
  // search, in deterministic mode before the safety net. Verify prepares on first use if it
  // was not called. Returns the wall time it took in ms (0 when already prepared).
  virtual double PrepareVerifier() { return 0.0; }
  // Whether the frame sees an obstacle on the trajectory: a measured point within the planning
  // radius of it. Unlike a failed IsFree (which also fails for what the view does not cover),
  // this is evidence against a trajectory that an earlier frame cleared; the receding horizon
  // brakes on it (docs/safety.md, "Safety of the receding horizon"). The default, for
  // stages without measurements, is !IsFree.
  virtual bool SeesObstacle(const core::Trajectory& traj) { return !IsFree(traj); }
  // Whether the frame shows a surface inside the ball B(p_W, r) (world frame), as SeesObstacle
  // tests each sample; false where it cannot tell (room to rest, docs/scheduler.md).
  virtual bool SeesObstacleAt(const core::Vec3&, double) { return false; }
  // The blind zone (docs/safety.md): whether the parts of traj that the pyramids and Verify
  // leave out, nearer to the camera than min_check_depth, are free by the frame memory
  // (core/frame_memory.h). Stages without a blind zone return true.
  virtual bool BlindZoneFree(const core::Trajectory&) { return true; }
  // Whether every part of traj is free by the frame memory alone (the current view and the
  // remembered frames): the check for a trajectory that leaves the current view. Stages
  // without a memory return false.
  virtual bool RememberedFree(const core::Trajectory&) { return false; }
  // The frame memory the stage checks against (nullptr without one): the way out reads the
  // cleared balls from it.
  virtual const core::FrameMemory* memory() const { return nullptr; }
  // Trajectories that passed the pyramids but not the blind zone, this frame.
  virtual long long blind_zone_rejections() const { return 0; }
  // Pyramids built so far for this frame.
  virtual long long pyramids() const = 0;
};

// Everything is free: for scenes without a depth image (e.g. `paplan cost`-like studies) and
// for tests of the scheduler's own logic.
class NoCollisionStage final : public CollisionStage {
 public:
  bool IsFree(const core::Trajectory&, std::uint64_t) override { return true; }
  bool Verify(const core::Trajectory&) override { return true; }
  long long pyramids() const override { return 0; }
};

}  // namespace paplan::scheduler
