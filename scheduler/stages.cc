#include "paplan/scheduler/stages.h"

#include "paplan/kernels/perception_reference.h"

namespace paplan::scheduler {

void ReferencePerceptionStage::Evaluate(core::CandidateBatch& batch, const int* lanes, int count,
                                        const core::Camera& camera, const std::vector<core::Vec3>& features,
                                        const core::PerceptionConfig& config) {
  for (int i = 0; i < count; ++i) {
    const int lane = lanes[i];
    const core::Trajectory traj = batch.trajectory(lane);
    const core::YawProfile yaw = batch.yaw_profile(lane);
    const auto poses = kernels::SamplePoses(traj, yaw, config.sample_dt);
    const kernels::PerceptionCost pc =
        kernels::PerceptionCostReference(poses, camera, features, config.min_visible_features);
    batch.c_perc()[lane] = pc.c_perc;
    if (pc.degenerate) batch.stage()[lane] = core::Stage::kPerceptionDegenerate;
  }
}

}  // namespace paplan::scheduler
