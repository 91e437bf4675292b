#include "paplan/scheduler/frame_collision.h"

namespace paplan::scheduler {

core::Expected<std::unique_ptr<FrameCollisionStage>> FrameCollisionStage::Create(const core::DepthImage& depth,
                                                                                 const core::Camera& camera,
                                                                                 const core::VehicleState& capture,
                                                                                 const core::PlannerConfig& config,
                                                                                 bool deterministic) {
  // DepthMesh::Build checks that the camera matches the image, before the pyramid set needs it.
  std::unique_ptr<FrameCollisionStage> s(new FrameCollisionStage());
  s->deterministic_ = deterministic;
  s->radius_plan_ = config.radius_plan;
  kernels::DepthMeshParams mesh_params;
  mesh_params.min_check_depth = config.min_check_depth;
  auto mesh = kernels::DepthMesh::Build(depth, camera, mesh_params);
  if (!mesh.ok()) return mesh.status();
  s->mesh_ = std::move(mesh).value();
  core::CollisionConfig cc;
  cc.pyramid.radius = config.radius_plan;
  cc.pyramid.min_check_depth = config.min_check_depth;
  cc.publish = deterministic ? core::PublishMode::kDeferred : core::PublishMode::kImmediate;
  s->set_ = std::make_unique<core::PyramidSet>(depth, camera, cc);
  s->R_WC_ = capture.R_WB * camera.R_BC;
  s->t_WC_ = capture.p + capture.R_WB * camera.t_BC;
  s->set_->SetCameraPose(s->R_WC_, s->t_WC_);
  return s;
}

bool FrameCollisionStage::IsFree(const core::Trajectory& traj, std::uint64_t tag) {
  return set_->CheckWorld(traj, tag).free;
}

bool FrameCollisionStage::Verify(const core::Trajectory& traj) {
  const core::Trajectory traj_C = traj.Transformed(R_WC_.transpose(), t_WC_);
  return mesh_->CheckTrajectory(traj_C, radius_plan_, radius_plan_ / 4.0).free_within_tolerance();
}

}  // namespace paplan::scheduler
