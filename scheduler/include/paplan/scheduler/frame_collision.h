// The collision stage of one depth frame: the RAPPIDS pyramid set (core/collision_checker.h)
// for the check, and the Embree depth mesh (kernels/depth_mesh.h) for the safety net. The
// mesh is built by PrepareVerifier (or on the first Verify), not by Create, so that PlanFrame
// can build it on one worker while the others search: at 640×480 it is a large part of a
// frame (docs/scheduler.md). That mesh leaves out what lies deeper than any candidate can
// reach (sampling depth_max + r + 1 m, see kernels::DepthMeshParams::max_depth), which changes
// no verdict; a chosen trajectory that goes deeper is verified on the full mesh, built then.
//
// Frames: the depth image was captured by `camera` at the vehicle state `capture` (world
// frame); candidates arrive in the world frame and are mapped into that camera frame. The
// safety net verifies a chosen trajectory with the planning radius, sampled at ≤ r/4 spacing,
// within the SPEC §5 tolerance max(1 cm, Z/f). What both leave out, nearer than
// min_check_depth, is checked against a frame memory (core/frame_memory.h): the session's, which
// holds this frame as its current view, or, when none is given, one of this frame alone (as if
// the vehicle had just been launched here, with its launch ball).
#pragma once

#include <atomic>
#include <memory>
#include <mutex>

#include "paplan/core/candidate_sampler.h"
#include "paplan/core/collision_checker.h"
#include "paplan/core/config.h"
#include "paplan/core/frame_memory.h"
#include "paplan/kernels/depth_mesh.h"
#include "paplan/scheduler/stages.h"

namespace paplan::scheduler {

class FrameCollisionStage final : public CollisionStage {
 public:
  // In deterministic mode (DeterministicMode(config), frame_planner.h) new pyramids are
  // published between batches (PublishMode::kDeferred), so that verdicts do not depend on the
  // thread count; in budget mode at once. Checks the image against the camera;
  // copies the image for the mesh that PrepareVerifier builds later. mesh_cache (optional,
  // must outlive the stage): a planner running frame after frame passes the same cache, and
  // the mesh is rebuilt in place and given back when the stage is destroyed.
  static core::Expected<std::unique_ptr<FrameCollisionStage>> Create(const core::DepthImage& depth,
                                                                     const core::Camera& camera,
                                                                     const core::VehicleState& capture,
                                                                     const core::PlannerConfig& config,
                                                                     kernels::DepthMeshCache* mesh_cache = nullptr,
                                                                     const core::FrameMemory* memory = nullptr);
  ~FrameCollisionStage() override;

  // The pyramids, then the blind zone on the memory (BlindZoneFree).
  bool IsFree(const core::Trajectory& traj, std::uint64_t tag) override;
  bool DeterministicInParallel() const override { return deterministic_; }
  void EndBatch() override { set_->Publish(); }
  bool Verify(const core::Trajectory& traj) override;
  // A depth pixel whose point lies within the planning radius of a sample of traj (samples at
  // ≤ r/4 spacing, in front of the camera by more than r), by brute force over each sample's
  // image footprint. Invalid pixels count as the invalid-depth policy made them.
  bool SeesObstacle(const core::Trajectory& traj) override;
  // The same test for one ball B(p_W, r).
  bool SeesObstacleAt(const core::Vec3& p_W, double r) override;
  // Samples (≤ r/4 apart) nearer than min_check_depth in this camera's frame have free balls of
  // the planning radius in the memory; always true with blind_zone = unchecked.
  bool BlindZoneFree(const core::Trajectory& traj) override;
  bool RememberedFree(const core::Trajectory& traj) override;
  const core::FrameMemory* memory() const override { return memory_; }
  // Lays out the Embree mesh once (thread-safe; later calls wait for the first): its vertices,
  // its triangles tile by tile and the field-of-view walls. The tiles' BVHs are built by the
  // Verify calls that reach them (kernels/depth_mesh.h, "Tiles"), so a frame pays for the part
  // of the mesh its verified trajectories come near. An Embree failure makes every Verify that
  // needs it fail, so the frame has no verified choice. Builds run under an isolated TBB context.
  double PrepareVerifier() override;
  // How many Verify calls needed the full mesh (a trajectory deeper than the capped mesh).
  long long full_mesh_verifications() const { return full_mesh_uses_.load(); }
  long long pyramids() const override { return set_->size(); }
  long long blind_zone_rejections() const override { return blind_zone_rejections_.load(); }

  const core::PyramidSet& pyramid_set() const { return *set_; }
  // The camera pose at capture, world frame.
  const core::Mat3& R_WC() const { return R_WC_; }
  const core::Vec3& t_WC() const { return t_WC_; }

 private:
  FrameCollisionStage() = default;
  // SeesObstacle's test for one ball, centred at p in the camera frame.
  bool SeesObstacleNear(const core::Vec3& p, double r) const;
  std::unique_ptr<core::PyramidSet> set_;
  core::DepthImage depth_;
  core::Camera camera_;
  kernels::DepthMeshParams mesh_params_;  // the frame's mesh: capped at the candidates' reach
  std::once_flag mesh_once_;
  std::unique_ptr<kernels::DepthMesh> mesh_;
  std::once_flag full_mesh_once_;
  std::unique_ptr<kernels::DepthMesh> full_mesh_;
  std::atomic<long long> full_mesh_uses_{0};
  std::atomic<long long> blind_zone_rejections_{0};
  kernels::DepthMeshCache* mesh_cache_ = nullptr;
  core::Mat3 R_WC_;
  core::Vec3 t_WC_;
  double radius_plan_ = 0.46;
  double min_check_depth_ = 1.0;
  bool check_blind_zone_ = true;
  bool deterministic_ = false;
  std::unique_ptr<core::FrameMemory> own_memory_;  // when Create was given none
  const core::FrameMemory* memory_ = nullptr;
};

}  // namespace paplan::scheduler
