#include "paplan/scheduler/frame_planner.h"

// PlanFrame: the lane runner's schedules (lane_runner.h), then the verifier (verifier.h).
#include "paplan/scheduler/frame_planner.h"

#include <algorithm>
#include <chrono>
#include <optional>
#include <tbb/info.h>
#include <tbb/task_arena.h>

#include "lane_runner.h"
#include "paplan/core/seed.h"
#include "paplan/kernels/perception_reference.h"
#include "verifier.h"

namespace paplan::scheduler {

using core::Stage;
using internal::EnginePtr;
using internal::LaneRunner;
using internal::MakeChoice;
using internal::MakeEngine;
using internal::MsBetween;
using internal::MsSince;
using internal::ChooseVerified;
using internal::Rescue;
using internal::RescueList;
using internal::RunBudget;
using internal::RunDeterministic;
using internal::TopK;
using Duration = FrameClock::duration;
using TimePoint = FrameClock::time_point;

core::Expected<core::Stage> EvaluateOne(const FrameInput& in, CollisionStage& collision, kernels::Backend backend,
                                        const Choice& spec, Choice* out, EnginePtr* engine) {
  const core::PlannerConfig& cfg = in.config;
  if (const core::Status s = kernels::CheckBackend(backend); !s.ok()) return s;
  const LaneRunner run(in, collision, SteadyFrameClock::Instance());  // its times are not reported
  core::CandidateBatch batch(cfg.yaw_policy(in.goal));
  batch.Add(spec.p0, spec.v0, spec.a0, spec.pf, spec.T, spec.yaw0, spec.id, spec.yaw_end);
  run.Feasibility(&batch);
  run.Collide(batch, 0);
  if (batch.stage()[0] == Stage::kPending && run.use_perception()) {
    const int lane = 0;
    EnginePtr own;
    EnginePtr& use = engine ? *engine : own;
    if (!use) use = MakeEngine(in, backend);
    if (!use) return core::Status::InvalidArgument("perception: the scene is invalid for the engine");
    LaneRunner::Perceive(use.get(), batch, &lane, 1);
  }
  Counters unused;
  TopK top;
  run.Finish(batch, 1, &unused, &top, nullptr, nullptr);
  *out = MakeChoice(batch, 0);
  return core::Stage(batch.stage()[0]);
}

std::uint64_t StreamSeed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

std::uint64_t FrameSeed(std::uint64_t seed, std::uint64_t frame) { return core::DeriveSeed(seed, frame); }

core::Expected<FrameResult> PlanFrame(const FrameInput& in, CollisionStage& collision, kernels::Backend backend,
                                      std::optional<TimePoint> start_at, double margin_ms,
                                      const FrameControl& control) {
  const FrameClock& clock = control.frame_clock();
  const TimePoint start = start_at ? *start_at : clock.now();
  const core::PlannerConfig& cfg = in.config;
  if (cfg.k_perc != 0.0) {
    if (const core::Status s = kernels::CheckBackend(backend); !s.ok()) return s;
    if (!MakeEngine(in, backend)) return core::Status::InvalidArgument("perception: the scene is invalid for the engine");
  }
  const int threads = cfg.threads > 0 ? cfg.threads : tbb::info::default_concurrency();
  tbb::task_arena arena(threads);
  FrameResult result;
  TopK top;
  RescueList rescue(cfg.rescue_candidates);

  const auto after_ms = [&start](double ms) {
    return start + std::chrono::duration_cast<Duration>(std::chrono::duration<double, std::milli>(ms));
  };
  const TimePoint deadline = after_ms(BudgetMs(cfg, margin_ms));
  if (DeterministicMode(cfg)) {
    RunDeterministic(in, collision, backend, control, arena, &result.counters, &top, &rescue,
                     in.record_candidates ? &result.candidates : nullptr);
  } else {
    RunBudget(in, collision, backend, control, arena, threads, deadline, &result.counters, &top, &rescue,
              in.record_candidates ? &result.candidates : nullptr);
  }
  // By id (the head records its pruned candidates before the batch's others are decided).
  std::sort(result.candidates.begin(), result.candidates.end(),
            [](const CandidateRecord& a, const CandidateRecord& b) { return a.id < b.id; });

  // Safety net: the chosen trajectory must pass the independent verification.
  const TimePoint search_end = clock.now();
  if (cfg.safety_net) result.counters.stage_ms.verifier_build_ms += collision.PrepareVerifier();  // 0 if built
  const TimePoint t0 = clock.now();
  std::optional<TimePoint> rescue_end;
  if (!DeterministicMode(cfg)) rescue_end = after_ms(FrameBudgetMs(cfg));
  Rescue(in, collision, backend, clock, rescue, rescue_end, &top, &result);
  ChooseVerified(in, collision, top, &result);
  if (result.best && cfg.k_perc == 0.0) {
    // The baseline never needed c_perc; report it for the chosen candidate alone.
    const core::Trajectory traj = result.best->trajectory();
    const core::YawProfile yaw(traj, cfg.yaw_policy(in.goal), result.best->yaw0, result.best->yaw_end);
    result.best->c_perc = kernels::PerceptionCostReference(kernels::SamplePoses(traj, yaw, cfg.perception.sample_dt),
                                                           in.perception_camera(), in.features, cfg.perception.min_visible_features)
                              .c_perc;
  }
  result.counters.stage_ms.verify_ms = MsSince(clock, t0);
  result.counters.pyramids = collision.pyramids();
  result.counters.blind_zone_rejections = collision.blind_zone_rejections();
  const TimePoint end = clock.now();
  result.counters.stage_ms.total_ms = MsBetween(start, end);
  result.counters.finalize_ms = MsBetween(search_end, end);
  if (!DeterministicMode(cfg)) {
    result.counters.overrun_ms = std::max(0.0, result.counters.stage_ms.total_ms - FrameBudgetMs(cfg));
  }
  return result;
}

}  // namespace paplan::scheduler
