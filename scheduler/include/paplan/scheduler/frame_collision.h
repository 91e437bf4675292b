// The collision stage of one depth frame: the RAPPIDS pyramid set (core/collision_checker.h)
// for the check, and the Embree depth mesh (kernels/depth_mesh.h) for the safety net.
//
// Frames: the depth image was captured by `camera` at the vehicle state `capture` (world
// frame); candidates arrive in the world frame and are mapped into that camera frame. The
// safety net verifies a chosen trajectory with the planning radius, sampled at ≤ r/4 spacing,
// within the SPEC §5 tolerance max(1 cm, Z/f).
#pragma once

#include <memory>

#include "paplan/core/candidate_sampler.h"
#include "paplan/core/collision_checker.h"
#include "paplan/core/config.h"
#include "paplan/kernels/depth_mesh.h"
#include "paplan/scheduler/stages.h"

namespace paplan::scheduler {

class FrameCollisionStage final : public CollisionStage {
 public:
  // deterministic: new pyramids are published between batches (PublishMode::kDeferred), so
  // that verdicts do not depend on the thread count. Builds the Embree mesh now: call it
  // outside any cancellable TBB context.
  static core::Expected<std::unique_ptr<FrameCollisionStage>> Create(const core::DepthImage& depth,
                                                                     const core::Camera& camera,
                                                                     const core::VehicleState& capture,
                                                                     const core::PlannerConfig& config,
                                                                     bool deterministic);

  bool IsFree(const core::Trajectory& traj, std::uint64_t tag) override;
  bool DeterministicInParallel() const override { return deterministic_; }
  void EndBatch() override { set_->Publish(); }
  bool Verify(const core::Trajectory& traj) override;
  long long pyramids() const override { return set_->size(); }

  const core::PyramidSet& pyramid_set() const { return *set_; }
  const kernels::DepthMesh& mesh() const { return *mesh_; }
  // The camera pose at capture, world frame.
  const core::Mat3& R_WC() const { return R_WC_; }
  const core::Vec3& t_WC() const { return t_WC_; }

 private:
  FrameCollisionStage() = default;
  std::unique_ptr<core::PyramidSet> set_;
  std::unique_ptr<kernels::DepthMesh> mesh_;
  core::Mat3 R_WC_;
  core::Vec3 t_WC_;
  double radius_plan_ = 0.46;
  bool deterministic_ = false;
};

}  // namespace paplan::scheduler
