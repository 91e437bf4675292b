// The pluggable stages of the frame pipeline (SPEC §7–8): collision and perception.
//
// The scheduler owns ordering, batching, pruning, parallelism and selection; what a stage
// computes lives behind these interfaces so that the collision checker (RAPPIDS pyramids of
// one depth frame) and the perception backend (scalar / SIMD / CUDA) plug in unchanged.
#pragma once

#include <memory>
#include <vector>

#include "paplan/core/camera.h"
#include "paplan/core/candidate_batch.h"
#include "paplan/core/config.h"
#include "paplan/core/trajectory.h"

namespace paplan::scheduler {

// Collision against one depth frame. IsFree and Verify may be called from several threads at
// once. The deterministic mode calls IsFree in candidate order from one thread, so that a
// lazily built pyramid set grows the same way whatever the thread count.
class CollisionStage {
 public:
  virtual ~CollisionStage() = default;
  // Whether the world-frame trajectory stays in free space (the exact pyramid test).
  virtual bool IsFree(const core::Trajectory& traj) = 0;
  // The independent verification of a chosen trajectory (Embree); true when verified free.
  virtual bool Verify(const core::Trajectory& traj) = 0;
  // Pyramids built so far for this frame.
  virtual long long pyramids() const = 0;
};

// Everything is free: for scenes without a depth image (e.g. `paplan cost`-like studies) and
// for tests of the scheduler's own logic.
class NoCollisionStage final : public CollisionStage {
 public:
  bool IsFree(const core::Trajectory&) override { return true; }
  bool Verify(const core::Trajectory&) override { return true; }
  long long pyramids() const override { return 0; }
};

// The perception cost of a set of lanes of a batch. For every lane in `lanes` it writes
// c_perc, and sets the stage to kPerceptionDegenerate when c_perc is +∞. One instance is used
// by one thread at a time; Clone() makes one per worker.
class PerceptionStage {
 public:
  virtual ~PerceptionStage() = default;
  virtual void Evaluate(core::CandidateBatch& batch, const int* lanes, int count, const core::Camera& camera,
                        const std::vector<core::Vec3>& features, const core::PerceptionConfig& config) = 0;
  virtual std::unique_ptr<PerceptionStage> Clone() const = 0;
  virtual const char* name() const = 0;
};

// The float64 reference (kernels/perception_reference.h), lane by lane.
class ReferencePerceptionStage final : public PerceptionStage {
 public:
  void Evaluate(core::CandidateBatch& batch, const int* lanes, int count, const core::Camera& camera,
                const std::vector<core::Vec3>& features, const core::PerceptionConfig& config) override;
  std::unique_ptr<PerceptionStage> Clone() const override { return std::make_unique<ReferencePerceptionStage>(); }
  const char* name() const override { return "scalar"; }
};

}  // namespace paplan::scheduler
