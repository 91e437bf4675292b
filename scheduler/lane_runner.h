// The frame planner's lane runner (frame_planner.h): the stages of SPEC §7 over one batch's
// lanes, the lists a frame keeps (the top 8, the starved fallbacks, the second opinion's
// candidates), and its two schedules, deterministic and budget mode (lane_runner.cc).
// Internal to paplan_scheduler.
#pragma once

#include <chrono>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include <tbb/task_arena.h>

#include "paplan/core/candidate_batch.h"
#include "paplan/kernels/perception_engine.h"
#include "paplan/scheduler/frame_planner.h"

namespace paplan::scheduler::internal {

using TimePoint = FrameClock::time_point;
using Duration = FrameClock::duration;
using core::Stage;

inline constexpr int kKeepBest = 8;  // fallbacks kept for the safety net
// Budget mode's perception calls: lanes per call (about 0.3 ms of work at 150 features).
inline constexpr int kPerceiveGroup = 16;

inline double MsBetween(TimePoint t0, TimePoint t1) { return std::chrono::duration<double, std::milli>(t1 - t0).count(); }

inline double MsSince(const FrameClock& clock, TimePoint t0) { return MsBetween(t0, clock.now()); }

// (c_tot, id) ordering: lower cost first, ties by candidate index (SPEC §8).
inline bool Better(const Choice& a, const Choice& b) {
  return a.c_tot < b.c_tot || (a.c_tot == b.c_tot && a.id < b.id);
}

// (c_speed, id) ordering: the colliding candidates most worth a second opinion first.
inline bool FasterToGoal(const Choice& a, const Choice& b) {
  return a.c_speed < b.c_speed || (a.c_speed == b.c_speed && a.id < b.id);
}

// The `capacity` first candidates seen in an ordering, sorted.
template <bool (*Before)(const Choice&, const Choice&)>
struct BestList {
  explicit BestList(int capacity) : capacity(capacity) {}
  int capacity;
  std::vector<Choice> items;
  bool full() const { return static_cast<int>(items.size()) >= capacity; }
  void Offer(const Choice& c) {
    if (capacity <= 0 || (full() && !Before(c, items.back()))) return;
    items.insert(std::upper_bound(items.begin(), items.end(), c, Before), c);
    if (static_cast<int>(items.size()) > capacity) items.pop_back();
  }
  void Merge(const BestList& o) {
    for (const Choice& c : o.items) Offer(c);
  }
};

// The kKeepBest best candidates seen (the safety net's fallbacks), and apart from them the
// kKeepBest best perception-degenerate ones by their cost without perception (the starved
// fallback, PlannerConfig::starved_fallback), which are chosen only when no candidate is
// evaluated.
struct TopK : BestList<Better> {
  TopK() : BestList(kKeepBest) {}
  double bound() const { return items.empty() ? std::numeric_limits<double>::infinity() : items.front().c_tot; }
  // What a candidate must beat to enter the list.
  double entry() const { return full() ? items.back().c_tot : std::numeric_limits<double>::infinity(); }
  void Merge(const TopK& o) {
    BestList::Merge(o);
    starved.Merge(o.starved);
  }
  BestList<Better> starved{kKeepBest};
};

// Colliding candidates kept for the second opinion (PlannerConfig::rescue_candidates).
using RescueList = BestList<FasterToGoal>;

// Adds the time of its scope on the frame's clock to *ms (a stage's CPU time on this thread).
class ScopedTimer {
 public:
  ScopedTimer(const FrameClock& clock, double* ms) : clock_(clock), ms_(ms), t0_(clock.now()) {}
  ~ScopedTimer() { *ms_ += MsSince(clock_, t0_); }
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;

 private:
  const FrameClock& clock_;
  double* ms_;
  TimePoint t0_;
};

inline Choice MakeChoice(const core::CandidateBatch& batch, int lane) {
  Choice c;
  c.p0 = batch.p0(lane);
  c.v0 = batch.v0(lane);
  c.a0 = batch.a0(lane);
  c.pf = batch.end_point(lane);
  c.T = batch.T()[lane];
  c.yaw0 = batch.yaw_start(lane);
  c.yaw_end = batch.yaw_end()[lane];
  c.c_perc = batch.c_perc()[lane];
  c.c_speed = batch.c_speed()[lane];
  c.c_tot = batch.c_tot()[lane];
  c.id = batch.id()[lane];
  return c;
}

using EnginePtr = std::unique_ptr<kernels::PerceptionEngine>;

// An engine with the frame's scene; the backend was checked before, so failure is internal.
inline EnginePtr MakeEngine(const FrameInput& in, kernels::Backend backend) {
  auto engine = kernels::MakePerceptionEngine(backend);
  if (!engine.ok()) return nullptr;
  if (!(*engine)->SetScene(in.perception_camera(), in.config.perception, in.features).ok()) return nullptr;
  return std::move(engine).value();
}

// The stages of SPEC §7 applied to one batch's lanes. The two schedules (RunDeterministic and
// RunBudget) differ only in how they order and parallelise these calls.
class LaneRunner {
 public:
  LaneRunner(const FrameInput& in, CollisionStage& collision, const FrameClock& clock)
      : in_(in), cfg_(in.config), collision_(collision), clock_(clock), use_perception_(in.config.k_perc != 0.0) {}

  bool use_perception() const { return use_perception_; }
  // The frame's clock: the stage times are read from it.
  const FrameClock& clock() const { return clock_; }

  // The cut inside the perception cost (kernels::CostCut) for a list whose entry is `entry`:
  // a lane that cannot enter the list cannot be chosen nor be a fallback. With pruning only
  // (the flag turns off both exact prunings, so that every candidate is evaluated to the end).
  std::optional<kernels::CostCut> Cut(double entry) const {
    if (!cfg_.prune) return std::nullopt;
    return kernels::CostCut{cfg_.k_perc, entry};
  }

  // Batch b's n candidates (SPEC §2), of which the first goal_candidates of batch 0 end at the
  // goal once it is within reach (the sampler still draws for those, so every other candidate
  // is the same with and without them); the exact speed-cost bound; feasibility (SPEC §4).
  // A candidate the bound prunes is counted (and recorded) here and never enters the batch:
  // its trajectory is built for its c_speed, and nothing else is paid for it. So the batch's
  // lanes are the survivors, ids ascending.
  void Head(std::uint64_t b, int n, double bound, core::CandidateBatch* batch, Counters* cnt,
            std::vector<CandidateRecord>* records) const;

  // Speed limit, input feasibility and the optional floor (SPEC §4) for every pending lane:
  // vectorised across lanes, with the scalar checks' exact verdicts (batch_feasibility.h).
  void Feasibility(core::CandidateBatch* batch) const;

  // The collision stage of a pending lane.
  void Collide(core::CandidateBatch& batch, int lane) const {
    Stage& st = batch.stage()[lane];
    if (st == Stage::kPending && !collision_.IsFree(batch.trajectory(lane), batch.id()[lane])) st = Stage::kCollision;
  }

  // Perception of lanes[0, count); a failing engine marks them degenerate (never chosen).
  // With cut, a lane may stop as kPerceptionCut (kernels::CostCut).
  static void Perceive(kernels::PerceptionEngine* engine, core::CandidateBatch& batch, const int* lanes, int count,
                       const kernels::CostCut* cut = nullptr) {
    if (engine && engine->Evaluate(&batch, lanes, count, nullptr, cut).ok()) return;
    for (int i = 0; i < count; ++i) batch.stage()[lanes[i]] = Stage::kPerceptionDegenerate;
  }

  // Whether the frame shows a surface within radius_plan + rest_clearance of the lane's end point.
  bool TightRest(const core::CandidateBatch& batch, int lane) const {
    return collision_.SeesObstacleAt(batch.end_point(lane), cfg_.radius_plan + cfg_.rest_clearance);
  }

  // Whether the lane ends within kDeadEndRadius of a dead end (FrameInput::dead_ends).
  bool NearDeadEnd(const core::CandidateBatch& batch, int lane) const {
    const core::Vec3 pf = batch.end_point(lane);
    for (const core::Vec3& d : in_.dead_ends)
      if ((pf - d).norm() <= kDeadEndRadius) return true;
    return false;
  }

  // Final costs, counts and the offer to the top list for lanes [0, n); colliding lanes are
  // offered to *rescue (when given) for a second opinion.
  void Finish(core::CandidateBatch& batch, int n, Counters* cnt, TopK* top, RescueList* rescue,
              std::vector<CandidateRecord>* records) const {
    ScopedTimer timer(clock_, &cnt->stage_ms.select_ms);
    for (int lane = 0; lane < n; ++lane) FinishLane(batch, lane, cnt, top, rescue, records);
  }

  // Finish for one lane (budget mode calls it as each lane is decided, so that the next lane
  // meets the improved bound).
  void FinishLane(core::CandidateBatch& batch, int lane, Counters* cnt, TopK* top, RescueList* rescue,
                  std::vector<CandidateRecord>* records) const;

 private:
  const FrameInput& in_;
  const core::PlannerConfig& cfg_;
  CollisionStage& collision_;
  const FrameClock& clock_;
  bool use_perception_;
};

// Deterministic mode (SPEC §8): batches in order, parallel lanes inside each; a cancellation
// (control) is read before each batch.
void RunDeterministic(const FrameInput& in, CollisionStage& collision, kernels::Backend backend,
                      const FrameControl& control, tbb::task_arena& arena, Counters* total, TopK* top,
                      RescueList* rescue, std::vector<CandidateRecord>* records);

// Budget mode: `workers` workers take batches until the deadline (on control's clock) or a
// cancellation, lane by lane through every stage; one of them first prepares the verifier
// (CollisionStage::PrepareVerifier) when the safety net is on. Sets total->deadline_hit or
// total->cancelled, whichever stopped the search.
void RunBudget(const FrameInput& in, CollisionStage& collision, kernels::Backend backend,
               const FrameControl& control, tbb::task_arena& arena, int workers, FrameClock::time_point deadline,
               Counters* total, TopK* top, RescueList* rescue, std::vector<CandidateRecord>* records);

}  // namespace paplan::scheduler::internal
