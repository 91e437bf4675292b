// One planning frame (SPEC §7–8): sample candidates, run the staged pipeline over SoA batches
// with TBB, keep the best. Receding-horizon state (the incumbent) lives in planner.h.
//
// Stage order per candidate (SPEC §7): the exact speed-cost bound (c_speed ≥ best c_tot so
// far: it cannot win, since c_perc ≥ 0), then the speed limit, input feasibility and floor,
// then collision, then the perception cost. Every generated candidate ends with exactly one
// reason code (core::Stage), so the counters add up:
//   generated = pruned + infeasible + colliding + perception_degenerate + evaluated.
//
// Both modes are schedules over one lane runner (lane_runner.h): generation, the bound and
// feasibility (vectorised across the batch's lanes) for a whole batch, then collision and
// perception per lane, then the final costs and counts.
// Modes (DeterministicMode below is the one switch):
// - Deterministic (config.candidates > 0): a fixed count in batches of kBatchSize. Batch b
//   draws its candidates from its own sampler seeded by SplitMix64(seed, b), so no batch
//   depends on another's random state. The pruning bound is the best c_tot after batch b − 1.
//   Feasibility runs on the calling thread, vectorised; collision runs over the lanes in
//   parallel when the stage keeps new pyramids private until the end of the batch
//   (CollisionStage::DeterministicInParallel, as FrameCollisionStage does in this mode), else
//   in candidate order on the calling thread; perception runs over the lanes in parallel.
//   Selection breaks ties by candidate index. The choice, its costs and every count are
//   bit-identical for any thread count; the stage times are measurements and are not.
// - Budget (otherwise): batches run in parallel until the deadline: the frame budget
//   (budget_ms, default the frame period) minus a measured margin for what follows the search;
//   every worker checks the clock before each batch, each candidate's collision check and each
//   perception call (a group of up to 16 candidates), so a stop is noticed within one such unit
//   of work (docs/scheduler.md, "Budget mode").
// The clock is the caller's (FrameControl, frame_clock.h; the steady clock by default), and so
// is a cancellation flag, read where the clock is.
//
// The files: this header (PlanFrame, EvaluateOne, the mode switch, the seeds); frame_types.h
// (the frame's input, result and counters); frame_budget.h (the budget and the measured
// margin); frame_clock.h (the clock and cancellation); and, internal to the library,
// lane_runner.{h,cc} (the stages over a batch's lanes and the two schedules) and
// verifier.{h,cc} (the second opinion and the safety net). The candidates a batch draws are
// core/frame_candidates.h.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>

#include "paplan/core/config.h"
#include "paplan/kernels/perception_engine.h"
#include "paplan/scheduler/frame_budget.h"
#include "paplan/scheduler/frame_clock.h"
#include "paplan/scheduler/frame_types.h"
#include "paplan/scheduler/stages.h"

namespace paplan::scheduler {

inline constexpr int kBatchSize = 64;
// Salts the seed of the end-yaw stream of yaw_mode aware (StreamSeed(seed ^ salt, batch)).
inline constexpr std::uint64_t kYawStreamSalt = 0x5941574159415741ull;

// Plans one frame with the given perception backend (one engine per worker thread; with
// config.k_perc == 0 the perception-agnostic baseline computes c_perc for the choice only).
// `start` is when the frame's clock started (a reading of control's clock; none: now, at the
// call): the deadline counts from it. Fails only when the backend is unavailable or the scene
// is invalid for it.
// margin_ms is the part of the frame period kept for what follows the search (the safety net,
// output); budget mode stops the search at start + BudgetMs(config, margin_ms).
// control: the clock every time of the frame is read from, and a cancellation flag
// (frame_clock.h); the default is the steady clock and no cancellation.
core::Expected<FrameResult> PlanFrame(const FrameInput& in, CollisionStage& collision,
                                      kernels::Backend backend = kernels::Backend::kScalar,
                                      std::optional<FrameClock::time_point> start = std::nullopt,
                                      double margin_ms = kDefaultMarginMs, const FrameControl& control = {});

// A frame's perception engine, kept between the single evaluations of one frame (EvaluateOne).
using FrameEngine = std::unique_ptr<kernels::PerceptionEngine>;

// Runs one explicit trajectory (min-jerk from p0, v0, a0 to rest at pf after T) through the
// same stages, without pruning: used to re-evaluate the incumbent on a new frame. Returns the
// final stage (kEvaluated when it passed everything) and fills *out's costs.
// engine: where the frame's perception engine is kept between such calls on one frame (the
// first call that needs one builds it); nullptr builds one for this call alone. The calls that
// share one must see one scene: in's perception camera, features and config.perception.
core::Expected<core::Stage> EvaluateOne(const FrameInput& in, CollisionStage& collision, kernels::Backend backend,
                                        const Choice& spec, Choice* out,
                                        FrameEngine* engine = nullptr);

// The one mode switch (SPEC §8): a fixed candidate count (config.candidates > 0) plans in
// deterministic mode, otherwise the frame runs to its budget. The collision stage's publish
// mode follows from it (FrameCollisionStage).
inline bool DeterministicMode(const core::PlannerConfig& config) { return config.candidates > 0; }

// SplitMix64 of (seed, stream): the per-batch seeds.
std::uint64_t StreamSeed(std::uint64_t seed, std::uint64_t stream);
// The seed of a session's frame k (PlannerSession::Step): core::DeriveSeed(seed, k), the rule of
// every entry point (`paplan run`, Python, the ROS node, the simulator's flights).
std::uint64_t FrameSeed(std::uint64_t seed, std::uint64_t frame);

}  // namespace paplan::scheduler
