#include "paplan/scheduler/frame_collision.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "paplan/core/feasibility.h"

#include "paplan/scheduler/frame_planner.h"

namespace paplan::scheduler {

namespace {
// 32 × 32 blocks: 300 tiles at 640×480, each a small build (docs/collision.md, "The verifier's
// tiles").
constexpr int kVerifierTileBlocks = 32;
}  // namespace

core::Expected<std::unique_ptr<FrameCollisionStage>> FrameCollisionStage::Create(const core::DepthImage& depth,
                                                                                 const core::Camera& camera,
                                                                                 const core::VehicleState& capture,
                                                                                 const core::PlannerConfig& config,
                                                                                 kernels::DepthMeshCache* mesh_cache,
                                                                                 const core::FrameMemory* memory) {
  if (const core::Status st = kernels::DepthMesh::CheckInput(depth, camera); !st.ok()) return st;
  std::unique_ptr<FrameCollisionStage> s(new FrameCollisionStage());
  const bool deterministic = DeterministicMode(config);
  s->deterministic_ = deterministic;
  s->radius_plan_ = config.radius_plan;
  s->depth_ = depth;
  s->camera_ = camera;
  s->mesh_cache_ = mesh_cache;
  s->mesh_params_.min_check_depth = config.min_check_depth;
  // Candidates end at depth ≤ depth_max; 1 m more leaves room for overshoot before the rest.
  s->mesh_params_.max_depth = config.sampling.depth_max + config.radius_plan + 1.0;
  // The frame verifies a few trajectories: its mesh is built tile by tile where they go
  // (kernels/depth_mesh.h, "Tiles"), not over the whole image.
  s->mesh_params_.tile_blocks = kVerifierTileBlocks;
  core::CollisionConfig cc;
  cc.pyramid.radius = config.radius_plan;
  cc.pyramid.min_check_depth = config.min_check_depth;
  cc.publish = deterministic ? core::PublishMode::kDeferred : core::PublishMode::kImmediate;
  s->set_ = std::make_unique<core::PyramidSet>(depth, camera, cc);
  s->R_WC_ = capture.R_WB * camera.R_BC;
  s->t_WC_ = capture.p + capture.R_WB * camera.t_BC;
  s->set_->SetCameraPose(s->R_WC_, s->t_WC_);
  s->min_check_depth_ = config.min_check_depth;
  s->check_blind_zone_ = config.blind_zone == core::BlindZone::kMemory;
  if (memory == nullptr) {
    s->own_memory_ = std::make_unique<core::FrameMemory>(config.memory_config());
    s->own_memory_->Add(depth, camera, s->R_WC_, s->t_WC_);
    memory = s->own_memory_.get();
  }
  s->memory_ = memory;
  return s;
}

FrameCollisionStage::~FrameCollisionStage() {
  if (mesh_cache_ && mesh_) mesh_cache_->Give(std::move(mesh_));
}

bool FrameCollisionStage::IsFree(const core::Trajectory& traj, std::uint64_t tag) {
  if (!set_->CheckWorld(traj, tag).free) return false;
  if (BlindZoneFree(traj)) return true;
  blind_zone_rejections_.fetch_add(1, std::memory_order_relaxed);
  return false;
}

double FrameCollisionStage::PrepareVerifier() {
  double ms = 0.0;
  std::call_once(mesh_once_, [&] {
    const auto t0 = std::chrono::steady_clock::now();
    auto mesh = mesh_cache_ ? mesh_cache_->Build(depth_, camera_, mesh_params_)
                            : kernels::DepthMesh::Build(depth_, camera_, mesh_params_);
    if (mesh.ok()) mesh_ = std::move(mesh).value();
    ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  });
  return ms;
}

bool FrameCollisionStage::Verify(const core::Trajectory& traj) {
  PrepareVerifier();
  if (!mesh_) return false;
  const core::Trajectory traj_C = traj.Transformed(R_WC_.transpose(), t_WC_);
  const kernels::DepthMesh* mesh = mesh_.get();
  if (!mesh_->Covers(traj_C, radius_plan_)) {
    std::call_once(full_mesh_once_, [&] {
      kernels::DepthMeshParams params = mesh_params_;
      params.max_depth = std::numeric_limits<double>::infinity();
      auto full = kernels::DepthMesh::Build(depth_, camera_, params);
      if (full.ok()) full_mesh_ = std::move(full).value();
    });
    if (!full_mesh_) return false;
    ++full_mesh_uses_;
    mesh = full_mesh_.get();
  }
  return mesh->CheckTrajectory(traj_C, radius_plan_, radius_plan_ / 4.0, kernels::CheckMode::kTolerance)
      .free_within_tolerance();
}

bool FrameCollisionStage::BlindZoneFree(const core::Trajectory& traj) {
  if (!check_blind_zone_) return true;
  const core::Mat3 R_CW = R_WC_.transpose();
  return memory_->TrajectoryFree(traj, radius_plan_, [&](const core::Vec3& p_W) {
    return (R_CW * (p_W - t_WC_)).z() < min_check_depth_;
  });
}

bool FrameCollisionStage::RememberedFree(const core::Trajectory& traj) {
  return memory_->TrajectoryFree(traj, radius_plan_, [](const core::Vec3&) { return true; });
}

bool FrameCollisionStage::SeesObstacle(const core::Trajectory& traj) {
  const core::Trajectory traj_C = traj.Transformed(R_WC_.transpose(), t_WC_);
  const double r = radius_plan_, T = traj_C.duration();
  const int n = std::max(2, static_cast<int>(std::ceil(core::MaxSpeed(traj_C) * T / (r / 4.0))) + 1);
  for (int k = 0; k < n; ++k)
    if (SeesObstacleNear(traj_C.Position(T * k / (n - 1)), r)) return true;
  return false;
}

bool FrameCollisionStage::SeesObstacleAt(const core::Vec3& p_W, double r) {
  return SeesObstacleNear(R_WC_.transpose() * (p_W - t_WC_), r);
}

bool FrameCollisionStage::SeesObstacleNear(const core::Vec3& p, double r) const {
  if (!(p.z() > r)) return false;  // the sphere reaches the camera: nothing in the image bounds it
  // The ball's image footprint (its bounding box's), one pixel added each side.
  double bu0, bu1, bv0, bv1;
  camera_.BallImageBounds(p, r, &bu0, &bu1, &bv0, &bv1);
  const auto clamp = [](double x, int hi) { return static_cast<int>(std::clamp(x, 0.0, static_cast<double>(hi))); };
  const int u0 = clamp(std::floor(bu0 - 1.0), depth_.width() - 1), u1 = clamp(std::ceil(bu1 + 1.0), depth_.width() - 1);
  const int v0 = clamp(std::floor(bv0 - 1.0), depth_.height() - 1), v1 = clamp(std::ceil(bv1 + 1.0), depth_.height() - 1);
  for (int v = v0; v <= v1; ++v)
    for (int u = u0; u <= u1; ++u) {
      const float d = depth_.at(u, v);
      if (std::isfinite(d) && d > 0.0f && (camera_.Deproject(u, v, d) - p).norm() < r) return true;
    }
  return false;
}

}  // namespace paplan::scheduler
