#include "paplan/scheduler/frame_types.h"

#include <cstring>

namespace paplan::scheduler {

using core::Stage;

FrameData FrameDataOf(const core::Frame& frame) {
  FrameData d;
  d.camera = frame.camera;
  d.vio_camera = frame.vio_camera;
  d.state = frame.state;
  d.yaw = frame.yaw;
  d.goal = frame.goal;
  d.features = frame.features;
  d.vio_lost = frame.vio_lost;
  d.position_std_m = frame.position_std_m;
  return d;
}

const char* CounterName(Stage stage) {
  switch (stage) {
    case Stage::kPruned:
    case Stage::kPerceptionCut: return "pruned";
    case Stage::kInfeasibleInput:
    case Stage::kSpeedLimit:
    case Stage::kFloor:
    case Stage::kTiltLimit: return "infeasible";
    case Stage::kCollision: return "colliding";
    case Stage::kPerceptionDegenerate: return "perception_degenerate";
    case Stage::kEvaluated: return "evaluated";
    case Stage::kPending:
    case Stage::kPadding: return nullptr;
  }
  return nullptr;
}

long long Counters::Named(const char* counter) const {
  long long n = 0;
  for (int s = 0; s < kStageCount; ++s) {
    const char* name = CounterName(static_cast<Stage>(s));
    if (name && std::strcmp(name, counter) == 0) n += by_stage[s];
  }
  return n;
}

long long Counters::generated() const {
  long long n = 0;
  for (int s = 0; s < kStageCount; ++s)
    if (CounterName(static_cast<Stage>(s))) n += by_stage[s];
  return n;
}

void AddCounts(Counters* into, const Counters& c) {
  for (int s = 0; s < kStageCount; ++s) into->by_stage[s] += c.by_stage[s];
  into->batches += c.batches;
  into->deadline_checks += c.deadline_checks;
  StageTimes& a = into->stage_ms;
  const StageTimes& b = c.stage_ms;
  a.generate_ms += b.generate_ms;
  a.prune_ms += b.prune_ms;
  a.feasibility_ms += b.feasibility_ms;
  a.collision_ms += b.collision_ms;
  a.perception_ms += b.perception_ms;
  a.select_ms += b.select_ms;
  a.verify_ms += b.verify_ms;
  a.verifier_build_ms += b.verifier_build_ms;
}

}  // namespace paplan::scheduler
