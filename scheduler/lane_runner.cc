#include "lane_runner.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <mutex>
#include <thread>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_group.h>

#include "paplan/core/frame_candidates.h"
#include "paplan/kernels/batch_feasibility.h"

namespace paplan::scheduler::internal {

// Batch b's n candidates (core::DrawCandidates: SPEC §2, with the goal candidates in batch 0
// and the aware end yaws), the exact speed-cost bound, feasibility (SPEC §4). A candidate the
// bound prunes is counted (and recorded) here and never enters the batch: its trajectory is
// built for its c_speed, and nothing else is paid for it. So the batch's lanes are the
// survivors, ids ascending.
void LaneRunner::Head(std::uint64_t b, int n, double bound, core::CandidateBatch* batch, Counters* cnt,
                      std::vector<CandidateRecord>* records) const {
  StageTimes* t = &cnt->stage_ms;
  {
    ScopedTimer timer(clock_, &t->generate_ms);
    batch->Reset(cfg_.yaw_policy(in_.goal));
    core::CandidateDraw draws[kBatchSize];
    core::DrawCandidates({in_.camera, in_.state, in_.yaw.angle, in_.goal}, cfg_, StreamSeed(cfg_.seed, b),
                         StreamSeed(cfg_.seed ^ kYawStreamSalt, b), b == 0, n, draws);
    for (int i = 0; i < n; ++i) {
      const core::CandidateDraw& s = draws[i];
      const std::uint64_t id = b * kBatchSize + static_cast<std::uint64_t>(i);
      const core::Trajectory traj = core::Trajectory::MinJerk(in_.state.p, in_.state.v, in_.state.a, s.pf_W, s.T);
      // c_speed ≥ the best c_tot so far cannot win, since c_perc ≥ 0 (SPEC §7).
      if (cfg_.prune && core::CandidateBatch::SpeedCost(traj, in_.goal) >= bound) {
        ++cnt->by_stage[static_cast<int>(Stage::kPruned)];
        if (records) records->push_back({id, s.pf_W, s.T, Stage::kPruned, std::numeric_limits<double>::quiet_NaN()});
        continue;
      }
      batch->Add(traj, s.pf_W, in_.yaw, id, s.yaw_end);
    }
  }
  ScopedTimer timer(clock_, &t->feasibility_ms);
  Feasibility(batch);
}

void LaneRunner::Feasibility(core::CandidateBatch* batch) const {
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

void LaneRunner::FinishLane(core::CandidateBatch& batch, int lane, Counters* cnt, TopK* top, RescueList* rescue,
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

}  // namespace paplan::scheduler::internal
