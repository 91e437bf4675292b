#include "verifier.h"

#include <algorithm>

namespace paplan::scheduler::internal {

void Rescue(const FrameInput& in, CollisionStage& collision, kernels::Backend backend, const FrameClock& clock,
            const RescueList& rescue, std::optional<TimePoint> end, TopK* top, FrameResult* result) {
  if (rescue.items.empty()) return;
  const LaneRunner run(in, collision, clock);
  const EnginePtr engine = run.use_perception() ? MakeEngine(in, backend) : nullptr;
  Counters& cnt = result->counters;
  core::CandidateBatch batch(in.config.yaw_policy(in.goal));
  Duration longest = Duration::zero();
  for (const Choice& c : rescue.items) {
    if (c.c_speed >= top->entry()) break;
    const TimePoint item_start = clock.now();
    if (end && item_start + longest >= *end) break;
    struct Longest {
      const FrameClock& clock;
      TimePoint from;
      Duration* longest;
      ~Longest() { *longest = std::max(*longest, clock.now() - from); }
    } timing{clock, item_start, &longest};
    const core::Trajectory traj = c.trajectory();
    const bool mesh_free = in.config.safety_net && collision.Verify(traj) && collision.BlindZoneFree(traj);
    if (!mesh_free && !collision.RememberedFree(traj)) continue;
    batch.Reset(in.config.yaw_policy(in.goal));
    batch.Add(c.p0, c.v0, c.a0, c.pf, c.T, c.yaw0, c.id, c.yaw_end);
    if (run.use_perception()) {
      const int lane = 0;
      LaneRunner::Perceive(engine.get(), batch, &lane, 1);
    }
    Counters one;
    run.Finish(batch, 1, &one, top, nullptr, nullptr);
    --cnt.by_stage[static_cast<int>(Stage::kCollision)];
    ++cnt.by_stage[static_cast<int>(batch.stage()[0])];
    ++cnt.rescued;
    if (result->candidates.size() > 0)
      for (CandidateRecord& r : result->candidates)
        if (r.id == c.id) {
          r.stage = batch.stage()[0];
          if (r.stage == Stage::kEvaluated) r.c_tot = batch.c_tot()[0];
        }
  }
}

void ChooseVerified(const FrameInput& in, CollisionStage& collision, const TopK& top, FrameResult* result) {
  const core::PlannerConfig& cfg = in.config;
  // Every listed candidate passed IsFree (its blind zone included) or the second opinion.
  const auto choose = [&](const std::vector<Choice>& list) {
    for (const Choice& c : list) {
      const core::Trajectory traj = c.trajectory();
      if (!cfg.safety_net || collision.Verify(traj)) {
        result->best = c;
        return;
      }
      ++result->counters.safety_net_rejections;
      if (collision.RememberedFree(traj)) {  // what the mesh does not see, the memory saw free
        ++result->counters.memory_accepts;
        result->best = c;
        return;
      }
    }
  };
  choose(top.items);
  // Feature starvation: no candidate was evaluated, and collision-free ones were left only for
  // their perception. The least costly of them without perception, rather than none.
  if (top.items.empty() && !top.starved.items.empty()) {
    choose(top.starved.items);
    result->starved = result->best.has_value();
  }
}

}  // namespace paplan::scheduler::internal
