#include "paplan/scheduler/frame_planner.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <mutex>
#include <thread>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_group.h>
#include <tbb/task_arena.h>

#include "paplan/kernels/batch_feasibility.h"
#include "paplan/kernels/perception_reference.h"

namespace paplan::scheduler {

namespace {

using Clock = std::chrono::steady_clock;
using core::Stage;

constexpr int kKeepBest = 8;  // fallbacks kept for the safety net

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// (c_tot, id) ordering: lower cost first, ties by candidate index (SPEC §8).
bool Better(const Choice& a, const Choice& b) {
  return a.c_tot < b.c_tot || (a.c_tot == b.c_tot && a.id < b.id);
}

// The kKeepBest best candidates seen, sorted.
struct TopK {
  std::vector<Choice> items;
  void Offer(const Choice& c) {
    if (static_cast<int>(items.size()) == kKeepBest && !Better(c, items.back())) return;
    items.insert(std::upper_bound(items.begin(), items.end(), c, Better), c);
    if (static_cast<int>(items.size()) > kKeepBest) items.pop_back();
  }
  void Merge(const TopK& o) {
    for (const Choice& c : o.items) Offer(c);
  }
  double bound() const { return items.empty() ? std::numeric_limits<double>::infinity() : items.front().c_tot; }
};

// Batch b: sampled candidates (SPEC §2), except that batch 0 starts with goal_candidates
// lanes ending at the goal when it is within reach. The sampler still draws for those lanes, so
// every other lane is the same with and without them.
void FillBatch(const FrameInput& in, std::uint64_t b, int count, core::CandidateBatch* batch) {
  const core::PlannerConfig& cfg = in.config;
  batch->Reset(cfg.yaw_policy(in.goal));
  core::CandidateSampler sampler(in.camera, in.state, cfg.sampling, StreamSeed(cfg.seed, b));
  const bool goal_in_reach = (in.goal - in.state.p).norm() <= cfg.sampling.depth_max;
  const int n_goal = (b == 0 && goal_in_reach) ? std::min(cfg.goal_candidates, count) : 0;
  for (int i = 0; i < count; ++i) {
    core::CandidateSample s = sampler.Next();
    if (i < n_goal) {
      s.pf_W = in.goal;
      s.T = n_goal == 1 ? cfg.sampling.T_min
                        : cfg.sampling.T_min + (cfg.sampling.T_max - cfg.sampling.T_min) * i / (n_goal - 1);
    }
    batch->Add(in.state.p, in.state.v, in.state.a, s.pf_W, s.T, in.yaw, b * kBatchSize + static_cast<std::uint64_t>(i));
  }
}

// Speed limit, input feasibility and the optional floor (SPEC §4) for every pending lane of the
// batch: vectorised across lanes, with the scalar checks' exact verdicts (batch_feasibility.h).
void CheckFeasibility(const core::PlannerConfig& cfg, core::CandidateBatch& batch) {
  kernels::FeasibilityLimits limits;
  limits.input = cfg.limits;
  limits.v_max = cfg.v_max;
  limits.has_floor = cfg.has_floor;
  limits.z_floor = cfg.z_floor;
  kernels::CheckFeasibilityBatch(&batch, limits);
}

Choice MakeChoice(const core::CandidateBatch& batch, int lane) {
  Choice c;
  c.p0 = batch.p0(lane);
  c.v0 = batch.v0(lane);
  c.a0 = batch.a0(lane);
  c.pf = core::Vec3(batch.pf(0)[lane], batch.pf(1)[lane], batch.pf(2)[lane]);
  c.T = batch.T()[lane];
  c.yaw0 = batch.yaw0()[lane];
  c.c_perc = batch.c_perc()[lane];
  c.c_speed = batch.c_speed()[lane];
  c.c_tot = batch.c_tot()[lane];
  c.id = batch.id()[lane];
  return c;
}

// Final costs, counts and the offer to the top list for lanes [0, n).
void Finish(const core::PlannerConfig& cfg, core::CandidateBatch& batch, int n, Counters* cnt, TopK* top,
            std::vector<CandidateRecord>* records) {
  for (int lane = 0; lane < n; ++lane) {
    Stage& st = batch.stage()[lane];
    if (st == Stage::kPending) {
      batch.c_tot()[lane] = kernels::TotalCost(cfg.k_perc, batch.c_perc()[lane], batch.c_speed()[lane]);
      st = Stage::kEvaluated;
      top->Offer(MakeChoice(batch, lane));
    }
    ++cnt->generated;
    if (records)
      records->push_back({batch.id()[lane], core::Vec3(batch.pf(0)[lane], batch.pf(1)[lane], batch.pf(2)[lane]),
                          batch.T()[lane], st});
    switch (st) {
      case Stage::kPruned: ++cnt->pruned; break;
      case Stage::kInfeasibleInput:
      case Stage::kSpeedLimit:
      case Stage::kFloor: ++cnt->infeasible; break;
      case Stage::kCollision: ++cnt->colliding; break;
      case Stage::kPerceptionDegenerate: ++cnt->perception_degenerate; break;
      case Stage::kEvaluated: ++cnt->evaluated; break;
      default: break;
    }
  }
}

using EnginePtr = std::unique_ptr<kernels::PerceptionEngine>;

// An engine with the frame's scene; the backend was checked before, so failure is internal.
EnginePtr MakeEngine(const FrameInput& in, kernels::Backend backend) {
  auto engine = kernels::MakePerceptionEngine(backend);
  if (!engine.ok()) return nullptr;
  if (!(*engine)->SetScene(in.perception_camera(), in.config.perception, in.features).ok()) return nullptr;
  return std::move(engine).value();
}

// Perception of lanes[0, count); a failing engine marks them degenerate (never chosen).
void EvaluatePerception(kernels::PerceptionEngine* engine, core::CandidateBatch& batch, const int* lanes, int count) {
  if (engine && engine->Evaluate(&batch, lanes, count).ok()) return;
  for (int i = 0; i < count; ++i) batch.stage()[lanes[i]] = Stage::kPerceptionDegenerate;
}

// Deterministic mode: batches in order, parallel lanes inside each.
void RunDeterministic(const FrameInput& in, CollisionStage& collision, kernels::Backend backend,
                      tbb::task_arena& arena, Counters* total, TopK* top, std::vector<CandidateRecord>* records) {
  const core::PlannerConfig& cfg = in.config;
  const bool use_perception = cfg.k_perc != 0.0;
  tbb::enumerable_thread_specific<EnginePtr> engines([&] { return MakeEngine(in, backend); });
  tbb::enumerable_thread_specific<double> perc_ms(0.0);
  core::CandidateBatch batch;
  std::vector<int> pending;
  const long long n_total = cfg.candidates;
  for (std::uint64_t b = 0; static_cast<long long>(b) * kBatchSize < n_total; ++b) {
    const int n = static_cast<int>(std::min<long long>(kBatchSize, n_total - static_cast<long long>(b) * kBatchSize));
    Counters cnt;
    ++cnt.batches;
    auto t0 = Clock::now();
    FillBatch(in, b, n, &batch);
    cnt.stage_ms.generate_ms += MsSince(t0);

    t0 = Clock::now();
    const double bound = top->bound();  // the best after batch b − 1 (SPEC §8)
    if (cfg.prune)
      for (int lane = 0; lane < n; ++lane)
        if (batch.c_speed()[lane] >= bound) batch.stage()[lane] = Stage::kPruned;
    cnt.stage_ms.prune_ms += MsSince(t0);

    t0 = Clock::now();
    CheckFeasibility(cfg, batch);  // vectorised across the batch's lanes
    cnt.stage_ms.feasibility_ms += MsSince(t0);

    // Collision: in parallel when the stage keeps new pyramids private until EndBatch, else in
    // candidate order on this thread. Either way the pyramid set grows deterministically.
    auto collide = [&](int lane) {
      if (batch.stage()[lane] == Stage::kPending && !collision.IsFree(batch.trajectory(lane), batch.id()[lane]))
        batch.stage()[lane] = Stage::kCollision;
    };
    t0 = Clock::now();
    if (collision.DeterministicInParallel()) {
      arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<int>(0, n, 4), [&](const tbb::blocked_range<int>& r) {
          for (int lane = r.begin(); lane < r.end(); ++lane) collide(lane);
        });
      });
      collision.EndBatch();
    } else {
      for (int lane = 0; lane < n; ++lane) collide(lane);
    }
    cnt.stage_ms.collision_ms += MsSince(t0);

    if (use_perception) {
      pending.clear();
      for (int lane = 0; lane < n; ++lane)
        if (batch.stage()[lane] == Stage::kPending) pending.push_back(lane);
      arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<int>(0, static_cast<int>(pending.size()), 1),
                          [&](const tbb::blocked_range<int>& r) {
                            const auto t = Clock::now();
                            EvaluatePerception(engines.local().get(), batch, pending.data() + r.begin(),
                                               r.end() - r.begin());
                            perc_ms.local() += MsSince(t);
                          });
      });
    }

    t0 = Clock::now();
    Finish(cfg, batch, n, &cnt, top, records);
    cnt.stage_ms.select_ms += MsSince(t0);
    AddCounts(total, cnt);
  }
  total->stage_ms.perception_ms += perc_ms.combine(std::plus<double>());
}

// Budget mode: workers take batches until the deadline, lane by lane through every stage.
void RunBudget(const FrameInput& in, CollisionStage& collision, kernels::Backend backend,
               tbb::task_arena& arena, int workers, Clock::time_point deadline, Counters* total, TopK* top,
               std::vector<CandidateRecord>* records) {
  const core::PlannerConfig& cfg = in.config;
  const bool use_perception = cfg.k_perc != 0.0;
  std::atomic<std::uint64_t> next_batch{0};
  std::atomic<bool> stop{false};
  std::mutex merge_mutex;
  std::atomic<double> shared_bound{std::numeric_limits<double>::infinity()};
  std::atomic<int> started{0};
  auto search = [&] {
    ++started;
    const EnginePtr engine = use_perception ? MakeEngine(in, backend) : nullptr;
    core::CandidateBatch batch;
    Counters cnt;
    TopK local;
    std::vector<CandidateRecord> local_records;
    while (!stop.load(std::memory_order_relaxed)) {
      ++cnt.deadline_checks;
      if (Clock::now() >= deadline) {
        stop = true;
        break;
      }
      const std::uint64_t b = next_batch.fetch_add(1);
      auto t0 = Clock::now();
      FillBatch(in, b, kBatchSize, &batch);
      cnt.stage_ms.generate_ms += MsSince(t0);
      ++cnt.batches;
      const double bound = std::min(local.bound(), shared_bound.load(std::memory_order_relaxed));
      t0 = Clock::now();
      if (cfg.prune)
        for (int lane = 0; lane < kBatchSize; ++lane)
          if (batch.c_speed()[lane] >= bound) batch.stage()[lane] = Stage::kPruned;
      cnt.stage_ms.prune_ms += MsSince(t0);
      t0 = Clock::now();
      CheckFeasibility(cfg, batch);
      cnt.stage_ms.feasibility_ms += MsSince(t0);
      int done = 0;
      for (int lane = 0; lane < kBatchSize; ++lane, ++done) {
        ++cnt.deadline_checks;
        if (Clock::now() >= deadline) {
          stop = true;
          break;
        }
        Stage& st = batch.stage()[lane];
        if (st != Stage::kPending) continue;
        auto t = Clock::now();
        if (!collision.IsFree(batch.trajectory(lane), batch.id()[lane])) st = Stage::kCollision;
        cnt.stage_ms.collision_ms += MsSince(t);
        if (st != Stage::kPending || !use_perception) continue;
        t = Clock::now();
        EvaluatePerception(engine.get(), batch, &lane, 1);
        cnt.stage_ms.perception_ms += MsSince(t);
      }
      // Only the lanes that finished count; a lane cut by the deadline was never decided.
      const auto t = Clock::now();
      Finish(cfg, batch, done, &cnt, &local, records ? &local_records : nullptr);
      cnt.stage_ms.select_ms += MsSince(t);
      double cur = shared_bound.load();
      while (local.bound() < cur && !shared_bound.compare_exchange_weak(cur, local.bound())) {
      }
    }
    std::lock_guard<std::mutex> lock(merge_mutex);
    AddCounts(total, cnt);
    top->Merge(local);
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
    if (cfg.safety_net) {
      // Embree builds in a task_arena of its own, which could draw TBB's worker threads away
      // before they take the searches: wait (briefly) until they have started.
      const Clock::time_point give_up = std::min(deadline, Clock::now() + std::chrono::milliseconds(2));
      while (started.load() < workers - 1 && Clock::now() < give_up) std::this_thread::yield();
      tbb::this_task_arena::isolate([&] { verifier_ms = collision.PrepareVerifier(); });
    }
    search();
    group.wait();
  });
  total->deadline_hit = true;
  total->stage_ms.verifier_build_ms += verifier_ms;
}

}  // namespace

core::Expected<core::Stage> EvaluateOne(const FrameInput& in, CollisionStage& collision, kernels::Backend backend,
                                        const Choice& spec, Choice* out) {
  const core::PlannerConfig& cfg = in.config;
  if (const core::Status s = kernels::CheckBackend(backend); !s.ok()) return s;
  core::CandidateBatch batch(cfg.yaw_policy(in.goal));
  batch.Add(spec.p0, spec.v0, spec.a0, spec.pf, spec.T, spec.yaw0, spec.id);
  CheckFeasibility(cfg, batch);
  Stage& st = batch.stage()[0];
  if (st == Stage::kPending && !collision.IsFree(batch.trajectory(0), spec.id)) st = Stage::kCollision;
  if (st == Stage::kPending && cfg.k_perc != 0.0) {
    const int lane = 0;
    const EnginePtr engine = MakeEngine(in, backend);
    if (!engine) return core::Status::InvalidArgument("perception: the scene is invalid for the engine");
    EvaluatePerception(engine.get(), batch, &lane, 1);
  }
  if (st == Stage::kPending) {
    batch.c_tot()[0] = kernels::TotalCost(cfg.k_perc, batch.c_perc()[0], batch.c_speed()[0]);
    st = Stage::kEvaluated;
  }
  *out = MakeChoice(batch, 0);
  return core::Stage(st);
}

void AddCounts(Counters* into, const Counters& c) {
  into->generated += c.generated;
  into->pruned += c.pruned;
  into->infeasible += c.infeasible;
  into->colliding += c.colliding;
  into->perception_degenerate += c.perception_degenerate;
  into->evaluated += c.evaluated;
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
                                      Clock::time_point start, double margin_ms) {
  const core::PlannerConfig& cfg = in.config;
  if (cfg.k_perc != 0.0) {
    if (const core::Status s = kernels::CheckBackend(backend); !s.ok()) return s;
    if (!MakeEngine(in, backend)) return core::Status::InvalidArgument("perception: the scene is invalid for the engine");
  }
  const int threads = cfg.threads > 0 ? cfg.threads : tbb::info::default_concurrency();
  tbb::task_arena arena(threads);
  FrameResult result;
  TopK top;

  const Clock::time_point deadline = start + std::chrono::duration_cast<Clock::duration>(
                                                 std::chrono::duration<double, std::milli>(BudgetMs(cfg, margin_ms)));
  if (cfg.candidates > 0) {
    RunDeterministic(in, collision, backend, arena, &result.counters, &top,
                     in.record_candidates ? &result.candidates : nullptr);
  } else {
    RunBudget(in, collision, backend, arena, threads, deadline, &result.counters, &top,
              in.record_candidates ? &result.candidates : nullptr);
    std::sort(result.candidates.begin(), result.candidates.end(),
              [](const CandidateRecord& a, const CandidateRecord& b) { return a.id < b.id; });
  }

  // Safety net: the chosen trajectory must pass the independent verification.
  const auto search_end = Clock::now();
  if (cfg.safety_net) result.counters.stage_ms.verifier_build_ms += collision.PrepareVerifier();  // 0 if built
  const auto t0 = Clock::now();
  for (const Choice& c : top.items) {
    if (!cfg.safety_net || collision.Verify(c.trajectory())) {
      result.best = c;
      break;
    }
    ++result.counters.safety_net_rejections;
  }
  if (result.best && cfg.k_perc == 0.0) {
    // The baseline never needed c_perc; report it for the chosen candidate alone.
    const core::Trajectory traj = result.best->trajectory();
    const core::YawProfile yaw(traj, cfg.yaw_policy(in.goal), result.best->yaw0);
    result.best->c_perc = kernels::PerceptionCostReference(kernels::SamplePoses(traj, yaw, cfg.perception.sample_dt),
                                                           in.perception_camera(), in.features, cfg.perception.min_visible_features)
                              .c_perc;
  }
  result.counters.stage_ms.verify_ms = MsSince(t0);
  result.counters.pyramids = collision.pyramids();
  const auto end = Clock::now();
  result.counters.stage_ms.total_ms = std::chrono::duration<double, std::milli>(end - start).count();
  result.counters.finalize_ms = std::chrono::duration<double, std::milli>(end - search_end).count();
  if (cfg.candidates <= 0) {
    result.counters.overrun_ms = std::max(0.0, result.counters.stage_ms.total_ms - FrameBudgetMs(cfg));
  }
  return result;
}

}  // namespace paplan::scheduler
