#include "paplan/scheduler/frame_planner.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <optional>
#include <random>
#include <thread>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_group.h>
#include <tbb/task_arena.h>

#include "paplan/core/seed.h"
#include "paplan/kernels/batch_feasibility.h"
#include "paplan/kernels/perception_reference.h"

namespace paplan::scheduler {

namespace {

using TimePoint = FrameClock::time_point;
using Duration = FrameClock::duration;
using core::Stage;

constexpr int kKeepBest = 8;  // fallbacks kept for the safety net
// Budget mode's perception calls: lanes per call (about 0.3 ms of work at 150 features).
constexpr int kPerceiveGroup = 16;

double MsBetween(TimePoint t0, TimePoint t1) { return std::chrono::duration<double, std::milli>(t1 - t0).count(); }

double MsSince(const FrameClock& clock, TimePoint t0) { return MsBetween(t0, clock.now()); }

// (c_tot, id) ordering: lower cost first, ties by candidate index (SPEC §8).
bool Better(const Choice& a, const Choice& b) {
  return a.c_tot < b.c_tot || (a.c_tot == b.c_tot && a.id < b.id);
}

// (c_speed, id) ordering: the colliding candidates most worth a second opinion first.
bool FasterToGoal(const Choice& a, const Choice& b) {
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

Choice MakeChoice(const core::CandidateBatch& batch, int lane) {
  Choice c;
  c.p0 = batch.p0(lane);
  c.v0 = batch.v0(lane);
  c.a0 = batch.a0(lane);
  c.pf = batch.end_point(lane);
  c.T = batch.T()[lane];
  c.yaw0 = batch.yaw0()[lane];
  c.yaw_end = batch.yaw_end()[lane];
  c.yaw_rate0 = batch.yaw_rate0(lane);
  c.yaw_acc0 = batch.yaw_acc0(lane);
  c.c_perc = batch.c_perc()[lane];
  c.c_speed = batch.c_speed()[lane];
  c.c_tot = batch.c_tot()[lane];
  c.id = batch.id()[lane];
  return c;
}

using EnginePtr = std::unique_ptr<kernels::PerceptionEngine>;

// An engine with the frame's scene; the backend was checked before, so failure is internal.
EnginePtr MakeEngine(const FrameInput& in, kernels::Backend backend) {
  auto engine = kernels::MakePerceptionEngine(backend);
  if (!engine.ok()) return nullptr;
  if (!(*engine)->SetScene(in.perception_camera(), in.config.perception, in.features).ok()) return nullptr;
  return std::move(engine).value();
}

// The stages of SPEC §7 applied to one batch's lanes. The two schedules below (deterministic
// and budget mode) differ only in how they order and parallelise these calls.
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
            std::vector<CandidateRecord>* records) const {
    StageTimes* t = &cnt->stage_ms;
    {
      ScopedTimer timer(clock_, &t->generate_ms);
      batch->Reset(cfg_.yaw_policy(in_.goal));
      core::CandidateSampler sampler(in_.camera, in_.state, cfg_.sampling, StreamSeed(cfg_.seed, b), in_.goal.z());
      const bool goal_in_reach = (in_.goal - in_.state.p).norm() <= cfg_.sampling.depth_max;
      const int n_goal = (b == 0 && goal_in_reach) ? std::min(cfg_.goal_candidates, n) : 0;
      // kAware: the end yaw, from a stream of its own so that the positions are those of the
      // other modes (yaw_policy.h).
      // (Seeded only then: the other modes' batches pay nothing.)
      const bool aware = cfg_.yaw_mode == core::YawMode::kAware;
      std::optional<std::mt19937_64> yaw_rng;
      if (aware) yaw_rng.emplace(StreamSeed(cfg_.seed ^ kYawStreamSalt, b));
      // The perception-agnostic planner (k_perc 0) has no reason to prefer a view: its end yaw
      // faces the goal, as the baseline's does under the goal rule.
      const double yaw_spread = cfg_.k_perc > 0.0 ? cfg_.yaw_spread : 0.0;
      std::uniform_real_distribution<double> spread(-yaw_spread, yaw_spread);
      for (int i = 0; i < n; ++i) {
        core::CandidateSample s = sampler.Next();
        if (i < n_goal) {
          s.pf_W = in_.goal;
          s.T = n_goal == 1 ? cfg_.sampling.T_min
                            : cfg_.sampling.T_min + (cfg_.sampling.T_max - cfg_.sampling.T_min) * i / (n_goal - 1);
        }
        double yaw_end = std::numeric_limits<double>::quiet_NaN();
        if (aware) {
          const core::Vec3 d = in_.goal - s.pf_W;
          // At the goal itself (the goal candidates) the yaw faces the goal from the start.
          const core::Vec3 e = d.head<2>().norm() > 1e-6 ? d : core::Vec3(in_.goal - in_.state.p);
          yaw_end = core::AwareEndYaw(in_.yaw, std::atan2(e.y(), e.x()) + spread(*yaw_rng));
          // A turn larger than the yaw rate limit allows in T goes as far as it does (5 % under
          // the limit, from rest), towards that yaw: facing away from the goal (after a way out
          // turned round) the candidates turn back over the next replans instead of all failing
          // the limit.
          const double reach = 0.95 * cfg_.yaw_rate_max * s.T / core::kYawBlendPeakRate;
          yaw_end = in_.yaw + std::clamp(yaw_end - in_.yaw, -reach, reach);
        }
        const std::uint64_t id = b * kBatchSize + static_cast<std::uint64_t>(i);
        const core::Trajectory traj = core::Trajectory::MinJerk(in_.state.p, in_.state.v, in_.state.a, s.pf_W, s.T);
        // c_speed ≥ the best c_tot so far cannot win, since c_perc ≥ 0 (SPEC §7).
        if (cfg_.prune && core::CandidateBatch::SpeedCost(traj, in_.goal) >= bound) {
          ++cnt->by_stage[static_cast<int>(Stage::kPruned)];
          if (records) records->push_back({id, s.pf_W, s.T, Stage::kPruned, std::numeric_limits<double>::quiet_NaN()});
          continue;
        }
        batch->Add(traj, s.pf_W, in_.yaw, id, yaw_end, in_.yaw_rate, in_.yaw_acceleration);
      }
    }
    ScopedTimer timer(clock_, &t->feasibility_ms);
    Feasibility(batch);
  }

  // Speed limit, input feasibility and the optional floor (SPEC §4) for every pending lane:
  // vectorised across lanes, with the scalar checks' exact verdicts (batch_feasibility.h).
  void Feasibility(core::CandidateBatch* batch) const {
    kernels::FeasibilityLimits limits;
    limits.input = cfg_.limits;
    limits.v_max = cfg_.v_max;
    limits.tilt_max = cfg_.tilt_max_rad();
    limits.has_floor = cfg_.has_floor;
    limits.z_floor = cfg_.z_floor;
    kernels::CheckFeasibilityBatch(batch, limits);
    // kAware: the yaw's own rate limit, at its exact peak over [0, T] (yaw_policy.h).
    const int n = batch->size();
    for (int lane = 0; lane < n; ++lane) {
      if (batch->stage()[lane] != Stage::kPending || batch->yaw_mode()[lane] != core::YawMode::kAware) continue;
      double c[6];
      for (int k = 0; k < 6; ++k) c[k] = batch->yaw_param(k)[lane];
      if (core::MaxYawRate(c, batch->T()[lane]) > cfg_.yaw_rate_max) batch->stage()[lane] = Stage::kInfeasibleInput;
    }
  }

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
                  std::vector<CandidateRecord>* records) const {
    Stage& st = batch.stage()[lane];
    if (st == Stage::kPending) {
      double& c_tot = batch.c_tot()[lane];
      c_tot = kernels::TotalCost(cfg_.k_perc, batch.c_perc()[lane], batch.c_speed()[lane]);
      // Room to rest, for the lanes that could enter the list: the cost only adds.
      if (cfg_.rest_clearance > 0.0 && c_tot < top->entry() && TightRest(batch, lane)) c_tot += cfg_.rest_cost;
      if (!in_.dead_ends.empty() && c_tot < top->entry() && NearDeadEnd(batch, lane)) c_tot += cfg_.rest_cost;
      st = Stage::kEvaluated;
      top->Offer(MakeChoice(batch, lane));
    } else if (st == Stage::kPerceptionDegenerate && cfg_.starved_fallback && top->items.empty()) {
      // Collision-free, but too few features along it: ranked without perception, in case no
      // candidate of the frame keeps enough in view (feature starvation).
      Choice c = MakeChoice(batch, lane);
      c.c_tot = c.c_speed;
      if (!in_.dead_ends.empty() && NearDeadEnd(batch, lane)) c.c_tot += cfg_.rest_cost;
      top->starved.Offer(c);
    } else if (st == Stage::kCollision && rescue) {
      rescue->Offer(MakeChoice(batch, lane));
    }
    ++cnt->by_stage[static_cast<int>(st)];
    if (records)
      records->push_back({batch.id()[lane], batch.end_point(lane), batch.T()[lane], st,
                          st == Stage::kEvaluated ? batch.c_tot()[lane] : std::numeric_limits<double>::quiet_NaN()});
  }

 private:
  const FrameInput& in_;
  const core::PlannerConfig& cfg_;
  CollisionStage& collision_;
  const FrameClock& clock_;
  bool use_perception_;
};

// Deterministic mode: batches in order, parallel lanes inside each.
void RunDeterministic(const FrameInput& in, CollisionStage& collision, kernels::Backend backend,
                      const FrameControl& control, tbb::task_arena& arena, Counters* total, TopK* top,
                      RescueList* rescue, std::vector<CandidateRecord>* records) {
  const LaneRunner run(in, collision, control.frame_clock());
  tbb::enumerable_thread_specific<EnginePtr> engines([&] { return MakeEngine(in, backend); });
  tbb::enumerable_thread_specific<double> perc_ms(0.0);
  core::CandidateBatch batch;
  std::vector<int> pending;
  const long long n_total = in.config.candidates;
  for (std::uint64_t b = 0; static_cast<long long>(b) * kBatchSize < n_total; ++b) {
    if (control.cancelled()) {
      total->cancelled = true;
      break;
    }
    const int n = static_cast<int>(std::min<long long>(kBatchSize, n_total - static_cast<long long>(b) * kBatchSize));
    Counters cnt;
    ++cnt.batches;
    run.Head(b, n, top->bound(), &batch, &cnt, records);  // the bound: the best after batch b − 1 (SPEC §8)
    const int m = batch.size();  // the candidates the bound left

    // Collision: in parallel when the stage keeps new pyramids private until EndBatch, else in
    // candidate order on this thread. Either way the pyramid set grows deterministically.
    {
      ScopedTimer timer(run.clock(), &cnt.stage_ms.collision_ms);
      if (collision.DeterministicInParallel()) {
        arena.execute([&] {
          tbb::parallel_for(tbb::blocked_range<int>(0, m, 4), [&](const tbb::blocked_range<int>& r) {
            for (int lane = r.begin(); lane < r.end(); ++lane) run.Collide(batch, lane);
          });
        });
        collision.EndBatch();
      } else {
        for (int lane = 0; lane < m; ++lane) run.Collide(batch, lane);
      }
    }

    if (run.use_perception()) {
      pending.clear();
      for (int lane = 0; lane < m; ++lane)
        if (batch.stage()[lane] == Stage::kPending) pending.push_back(lane);
      // The list's entry after batch b − 1, as for the pruning bound: the same for every thread count.
      const std::optional<kernels::CostCut> cut = run.Cut(top->entry());
      arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<int>(0, static_cast<int>(pending.size()), 1),
                          [&](const tbb::blocked_range<int>& r) {
                            ScopedTimer timer(run.clock(), &perc_ms.local());
                            LaneRunner::Perceive(engines.local().get(), batch, pending.data() + r.begin(),
                                                 r.end() - r.begin(), cut ? &*cut : nullptr);
                          });
      });
    }
    run.Finish(batch, m, &cnt, top, rescue, records);
    AddCounts(total, cnt);
  }
  total->stage_ms.perception_ms += perc_ms.combine(std::plus<double>());
}

// Budget mode: workers take batches until the deadline, lane by lane through every stage.
void RunBudget(const FrameInput& in, CollisionStage& collision, kernels::Backend backend,
               const FrameControl& control, tbb::task_arena& arena, int workers, TimePoint deadline,
               Counters* total, TopK* top, RescueList* rescue, std::vector<CandidateRecord>* records) {
  const FrameClock& clock = control.frame_clock();
  const LaneRunner run(in, collision, clock);
  std::atomic<std::uint64_t> next_batch{0};
  std::atomic<bool> stop{false};
  std::mutex merge_mutex;
  std::atomic<double> shared_bound{std::numeric_limits<double>::infinity()};
  std::atomic<int> started{0};
  // Why the search stopped: the first check that stopped it says (the deadline or the caller's
  // cancellation; the search has no other way out). A cancellation seen at the same check as
  // the deadline is the one reported.
  enum StopReason : int { kRunning, kDeadline, kCancelled };
  std::atomic<int> stop_reason{kRunning};
  // A clock check: true once the deadline has passed or the caller cancelled (and tells every
  // worker to stop).
  auto past_deadline = [&](Counters* cnt) {
    ++cnt->deadline_checks;
    int reason = kCancelled;
    if (!control.cancelled()) {
      if (clock.now() < deadline) return false;
      reason = kDeadline;
    }
    int running = kRunning;
    stop_reason.compare_exchange_strong(running, reason);
    stop = true;
    return true;
  };
  auto search = [&] {
    ++started;
    const EnginePtr engine = run.use_perception() ? MakeEngine(in, backend) : nullptr;
    core::CandidateBatch batch;
    Counters cnt;
    TopK local;
    RescueList local_rescue(rescue->capacity);
    std::vector<CandidateRecord> local_records;
    while (!stop.load(std::memory_order_relaxed) && !past_deadline(&cnt)) {
      const std::uint64_t b = next_batch.fetch_add(1);
      ++cnt.batches;
      run.Head(b, kBatchSize, std::min(local.bound(), shared_bound.load(std::memory_order_relaxed)), &batch, &cnt,
               records ? &local_records : nullptr);
      // The lanes through collision one by one, each decided lane entering the list at once,
      // so that the next meets the best bound so far (its speed cost may prune it now: the
      // bound may change at any time in this mode, SPEC §8); then the perception cost of the
      // survivors in groups of kPerceiveGroup, one engine call each (a call on many lanes runs
      // its kernels at their batch rate), cut short against the list's entry (CostCut).
      // Only the lanes that finished count; a lane cut by the deadline was never decided. The
      // clock is read before each lane's collision check and each group, not for the lanes that
      // the head already decided; the selection's time is the rest of the loop.
      const TimePoint loop_start = clock.now();
      const double staged_before = cnt.stage_ms.collision_ms + cnt.stage_ms.perception_ms;
      int survivors[kBatchSize];
      int n_survivors = 0;
      bool out_of_time = false;
      auto perceive = [&] {
        if (n_survivors == 0) return;
        if (past_deadline(&cnt)) {
          out_of_time = true;
          return;
        }
        {
          ScopedTimer timer(clock, &cnt.stage_ms.perception_ms);
          const std::optional<kernels::CostCut> cut = run.Cut(local.entry());
          LaneRunner::Perceive(engine.get(), batch, survivors, n_survivors, cut ? &*cut : nullptr);
        }
        for (int i = 0; i < n_survivors; ++i)
          run.FinishLane(batch, survivors[i], &cnt, &local, &local_rescue, records ? &local_records : nullptr);
        n_survivors = 0;
      };
      for (int lane = 0; lane < batch.size() && !out_of_time; ++lane) {
        Stage& st = batch.stage()[lane];
        if (st == Stage::kPending && in.config.prune &&
            batch.c_speed()[lane] >= std::min(local.bound(), shared_bound.load(std::memory_order_relaxed)))
          st = Stage::kPruned;
        if (st == Stage::kPending) {
          if (past_deadline(&cnt)) break;
          ScopedTimer timer(clock, &cnt.stage_ms.collision_ms);
          run.Collide(batch, lane);
        }
        if (st == Stage::kPending && run.use_perception()) {
          survivors[n_survivors++] = lane;
          if (n_survivors == kPerceiveGroup) perceive();
        } else {
          run.FinishLane(batch, lane, &cnt, &local, &local_rescue, records ? &local_records : nullptr);
        }
      }
      if (!out_of_time) perceive();
      cnt.stage_ms.select_ms +=
          std::max(0.0, MsSince(clock, loop_start) - (cnt.stage_ms.collision_ms + cnt.stage_ms.perception_ms - staged_before));
      double cur = shared_bound.load();
      while (local.bound() < cur && !shared_bound.compare_exchange_weak(cur, local.bound())) {
      }
    }
    std::lock_guard<std::mutex> lock(merge_mutex);
    AddCounts(total, cnt);
    top->Merge(local);
    rescue->Merge(local_rescue);
    if (records) records->insert(records->end(), local_records.begin(), local_records.end());
  };
  double verifier_ms = 0.0;
  arena.execute([&] {
    // workers − 1 searches start first; this thread builds what the safety net needs (the
    // Embree mesh), so that the build is paid inside the frame while the others search, and
    // then joins the search. Isolated: while it waits inside the build (Embree uses TBB) it
    // must not pick up a queued search, which would run until the deadline before the build
    // could finish.
    tbb::task_group group;
    for (int w = 1; w < workers; ++w) group.run(search);
    if (in.config.safety_net) {
      // Embree builds in a task_arena of its own, which could draw TBB's worker threads away
      // before they take the searches: wait (briefly) until they have started.
      const TimePoint give_up = std::min(deadline, clock.now() + std::chrono::milliseconds(2));
      while (started.load() < workers - 1 && clock.now() < give_up) std::this_thread::yield();
      tbb::this_task_arena::isolate([&] { verifier_ms = collision.PrepareVerifier(); });
    }
    search();
    group.wait();
  });
  total->deadline_hit = stop_reason.load() == kDeadline;
  total->cancelled = stop_reason.load() == kCancelled;
  total->stage_ms.verifier_build_ms += verifier_ms;
}

// The second opinion (PlannerConfig::rescue_candidates): the kept colliding candidates,
// fastest to the goal first, while they could still enter the top list (c_tot ≥ c_speed, since
// c_perc ≥ 0). One that the frame's Embree mesh verifies (with its blind zone clear), or that
// the frame memory clears on its own (it leaves the view where an earlier frame saw free
// space), is scored like any candidate; its count moves
// from colliding to evaluated (or perception_degenerate). In candidate order in both modes, so
// deterministic mode stays deterministic. In budget mode (`end` given) it stops before a
// candidate that would end past the frame's budget, at the longest one so far: the second opinion
// is part of the margin, not a reason to miss the deadline.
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
    batch.Add(c.p0, c.v0, c.a0, c.pf, c.T, c.yaw0, c.id, c.yaw_end, c.yaw_rate0, c.yaw_acc0);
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

}  // namespace

core::Expected<core::Stage> EvaluateOne(const FrameInput& in, CollisionStage& collision, kernels::Backend backend,
                                        const Choice& spec, Choice* out) {
  const core::PlannerConfig& cfg = in.config;
  if (const core::Status s = kernels::CheckBackend(backend); !s.ok()) return s;
  const LaneRunner run(in, collision, SteadyFrameClock::Instance());  // its times are not reported
  core::CandidateBatch batch(cfg.yaw_policy(in.goal));
  batch.Add(spec.p0, spec.v0, spec.a0, spec.pf, spec.T, spec.yaw0, spec.id, spec.yaw_end, spec.yaw_rate0, spec.yaw_acc0);
  run.Feasibility(&batch);
  run.Collide(batch, 0);
  if (batch.stage()[0] == Stage::kPending && run.use_perception()) {
    const int lane = 0;
    const EnginePtr engine = MakeEngine(in, backend);
    if (!engine) return core::Status::InvalidArgument("perception: the scene is invalid for the engine");
    LaneRunner::Perceive(engine.get(), batch, &lane, 1);
  }
  Counters unused;
  TopK top;
  run.Finish(batch, 1, &unused, &top, nullptr, nullptr);
  *out = MakeChoice(batch, 0);
  return core::Stage(batch.stage()[0]);
}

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

std::uint64_t StreamSeed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

std::uint64_t FrameSeed(std::uint64_t seed, std::uint64_t frame) { return core::DeriveSeed(seed, frame); }

double FrameBudgetMs(const core::PlannerConfig& config) {
  return config.budget_ms > 0.0 ? config.budget_ms : 1000.0 / core::kFrameRateHz;
}

double BudgetMs(const core::PlannerConfig& config, double margin_ms) {
  return std::max(1.0, FrameBudgetMs(config) - margin_ms);
}

void MeasuredMargin::Observe(double finalize_ms) {
  history_.push_back(finalize_ms);
  if (static_cast<int>(history_.size()) > kWindow) history_.erase(history_.begin());
  ms_ = 1.5 * *std::max_element(history_.begin(), history_.end()) + 0.5;
}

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
  // Every listed candidate passed IsFree (its blind zone included) or the second opinion.
  const auto choose = [&](const std::vector<Choice>& list) {
    for (const Choice& c : list) {
      const core::Trajectory traj = c.trajectory();
      if (!cfg.safety_net || collision.Verify(traj)) {
        result.best = c;
        return;
      }
      ++result.counters.safety_net_rejections;
      if (collision.RememberedFree(traj)) {  // what the mesh does not see, the memory saw free
        ++result.counters.memory_accepts;
        result.best = c;
        return;
      }
    }
  };
  choose(top.items);
  // Feature starvation: no candidate was evaluated, and collision-free ones were left only for
  // their perception. The least costly of them without perception, rather than none.
  if (top.items.empty() && !top.starved.items.empty()) {
    choose(top.starved.items);
    result.starved = result.best.has_value();
  }
  if (result.best && cfg.k_perc == 0.0) {
    // The baseline never needed c_perc; report it for the chosen candidate alone.
    const core::Trajectory traj = result.best->trajectory();
    const core::YawProfile yaw(traj, cfg.yaw_policy(in.goal), result.best->yaw0, result.best->yaw_end,
                               result.best->yaw_rate0, result.best->yaw_acc0);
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
