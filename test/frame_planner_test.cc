#include "paplan/scheduler/frame_planner.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <mutex>
#include <thread>
#include <vector>

#include "paplan/core/feasibility.h"
#include "paplan/kernels/perception_reference.h"
#include "paplan/scheduler/frame_collision.h"
#include "testing/depth_scenes.h"
#include "testing/fake_clock.h"
#include "testing/planner_scenes.h"
#include "testing/sanitized.h"

namespace paplan::scheduler {
namespace {

using testing::CasesUnlessSanitized;
using testing::RoomScene;
using testing::WallStage;

void ExpectCountersAddUp(const Counters& c) {
  EXPECT_EQ(c.generated(), c.pruned() + c.infeasible() + c.colliding() + c.perception_degenerate() + c.evaluated());
}

// Bitwise equality of doubles (EXPECT_EQ would accept -0 == 0 and reject NaN == NaN).
bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void ExpectIdentical(const FrameResult& a, const FrameResult& b) {
  ASSERT_EQ(a.best.has_value(), b.best.has_value());
  if (a.best) {
    EXPECT_EQ(a.best->id, b.best->id);
    EXPECT_TRUE(SameBits(a.best->c_tot, b.best->c_tot));
    EXPECT_TRUE(SameBits(a.best->c_perc, b.best->c_perc));
    EXPECT_TRUE(SameBits(a.best->c_speed, b.best->c_speed));
    EXPECT_EQ(a.best->pf, b.best->pf);
    EXPECT_TRUE(SameBits(a.best->T, b.best->T));
  }
  const Counters &x = a.counters, &y = b.counters;
  EXPECT_EQ(x.generated(), y.generated());
  EXPECT_EQ(x.pruned(), y.pruned());
  EXPECT_EQ(x.perception_cut(), y.perception_cut());
  EXPECT_EQ(x.infeasible(), y.infeasible());
  EXPECT_EQ(x.colliding(), y.colliding());
  EXPECT_EQ(x.perception_degenerate(), y.perception_degenerate());
  EXPECT_EQ(x.evaluated(), y.evaluated());
  EXPECT_EQ(x.pyramids, y.pyramids);
  EXPECT_EQ(x.safety_net_rejections, y.safety_net_rejections);
}

// Twenty frames, four under the sanitizers (testing/sanitized.h), as in the tests below that
// repeat the scalar float64 perception cost over many frames.
TEST(FramePlanner, OneAndTwoThreadsGiveBitIdenticalResultsOverTwentyFrames) {
  const int frames = CasesUnlessSanitized(20, 4);
  for (std::uint64_t seed = 1; seed <= static_cast<std::uint64_t>(frames); ++seed) {
    SCOPED_TRACE(::testing::Message() << "seed " << seed);
    FrameInput in = RoomScene(seed);
    in.config.candidates = 150;
    WallStage wall1(4.0, 0.46), wall2(4.0, 0.46);
    in.config.threads = 1;
    const FrameResult one = PlanFrame(in, wall1).value();
    in.config.threads = 2;
    const FrameResult two = PlanFrame(in, wall2).value();
    ExpectIdentical(one, two);
    ExpectCountersAddUp(one.counters);
    EXPECT_EQ(one.counters.generated(), 150);
    ASSERT_TRUE(one.best.has_value());
  }
}

TEST(FramePlanner, TheSimdBackendIsBitIdenticalOnOneAndTwoThreadsToo) {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    SCOPED_TRACE(::testing::Message() << "seed " << seed);
    FrameInput in = RoomScene(seed);
    in.config.candidates = 200;
    WallStage wall1(4.0, 0.46), wall2(4.0, 0.46);
    in.config.threads = 1;
    const FrameResult one = PlanFrame(in, wall1, kernels::Backend::kSimd).value();
    in.config.threads = 2;
    const FrameResult two = PlanFrame(in, wall2, kernels::Backend::kSimd).value();
    ExpectIdentical(one, two);
  }
}

TEST(FramePlanner, SimdAndScalarBackendsAgreeOnTheChoice) {
  const int frames = CasesUnlessSanitized(10, 4);
  int same = 0;
  for (std::uint64_t seed = 1; seed <= static_cast<std::uint64_t>(frames); ++seed) {
    FrameInput in = RoomScene(seed);
    in.config.candidates = 200;
    WallStage w1(4.0, 0.46), w2(4.0, 0.46);
    const FrameResult scalar = PlanFrame(in, w1, kernels::Backend::kScalar).value();
    const FrameResult simd = PlanFrame(in, w2, kernels::Backend::kSimd).value();
    ASSERT_TRUE(scalar.best && simd.best);
    EXPECT_NEAR(simd.best->c_tot, scalar.best->c_tot, 1e-4 * std::fabs(scalar.best->c_tot) + 1e-6);
    same += simd.best->id == scalar.best->id;
  }
  EXPECT_GE(same, frames - 1);  // a near-tie within the 1e-4 kernel tolerance may flip one choice
}

TEST(FramePlanner, AMissingBackendIsAnError) {
  FrameInput in = RoomScene(1);
  in.config.candidates = 16;
  NoCollisionStage free_space;
  if (kernels::CheckBackend(kernels::Backend::kCuda).ok()) GTEST_SKIP() << "a CUDA device is present";
  const auto r = PlanFrame(in, free_space, kernels::Backend::kCuda);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("cuda"), std::string::npos) << r.status().message();
}

TEST(FramePlanner, RepeatedRunsAreBitIdentical) {
  FrameInput in = RoomScene(99);
  in.config.candidates = 200;
  in.config.threads = 2;
  WallStage a(5.0, 0.46), b(5.0, 0.46);
  ExpectIdentical(PlanFrame(in, a).value(), PlanFrame(in, b).value());
}

// EvaluateOne with the frame's engine kept between calls (as RecedingHorizonPlanner::Step keeps
// one for the rest and the ways out) gives the costs of an engine built per call, to the bit,
// and builds the engine once.
TEST(FramePlanner, EvaluateOneKeepsOneEngineAndItsCostsAreAFreshEnginesCosts) {
  FrameInput in = RoomScene(99);
  in.config.candidates = 200;
  WallStage wall(5.0, 0.46);
  const FrameResult planned = PlanFrame(in, wall, kernels::Backend::kSimd).value();
  ASSERT_TRUE(planned.best);
  FrameEngine kept;
  const kernels::PerceptionEngine* first = nullptr;
  int evaluated = 0;
  for (const double scale : {1.0, 0.9, 1.2, 1.5, 0.8}) {
    Choice spec = *planned.best;
    spec.T *= scale;
    Choice fresh, shared;
    const core::Stage a = EvaluateOne(in, wall, kernels::Backend::kSimd, spec, &fresh).value();
    const core::Stage b = EvaluateOne(in, wall, kernels::Backend::kSimd, spec, &shared, &kept).value();
    EXPECT_EQ(a, b) << scale;
    EXPECT_TRUE(SameBits(fresh.c_perc, shared.c_perc)) << scale;
    EXPECT_TRUE(SameBits(fresh.c_tot, shared.c_tot)) << scale;
    if (b != core::Stage::kEvaluated) continue;
    ++evaluated;
    if (!first) first = kept.get();
    EXPECT_EQ(kept.get(), first) << "the engine is built once per frame";
  }
  EXPECT_GE(evaluated, 2);
  ASSERT_NE(first, nullptr);
}

TEST(FramePlanner, PruningOnAndOffChooseTheSameCandidate) {
  const int frames = CasesUnlessSanitized(8, 2), candidates = CasesUnlessSanitized(300, 150);
  long long pruned_total = 0;
  for (std::uint64_t seed = 1; seed <= static_cast<std::uint64_t>(frames); ++seed) {
    FrameInput in = RoomScene(seed);
    in.config.candidates = candidates;
    WallStage w1(6.0, 0.46), w2(6.0, 0.46);
    in.config.prune = true;
    const FrameResult on = PlanFrame(in, w1).value();
    in.config.prune = false;
    const FrameResult off = PlanFrame(in, w2).value();
    ASSERT_TRUE(on.best && off.best);
    EXPECT_EQ(on.best->id, off.best->id) << "seed " << seed;
    EXPECT_EQ(on.best->c_tot, off.best->c_tot);
    EXPECT_EQ(off.counters.pruned(), 0);
    EXPECT_LT(on.counters.evaluated(), off.counters.evaluated());
    ExpectCountersAddUp(on.counters);
    pruned_total += on.counters.pruned();
  }
  EXPECT_GT(pruned_total, 0);
  std::printf("pruning: %lld of %d candidates pruned over %d frames\n", pruned_total, frames * candidates, frames);
}

// The cut inside the perception cost (kernels::CostCut) on the SIMD backend, the one that
// cuts: pruning on chooses the bit-identical candidate, with the bit-identical costs, that full
// evaluation chooses.
TEST(FramePlanner, TheCutInsideThePerceptionCostChoosesWhatFullEvaluationChooses) {
  const int frames = CasesUnlessSanitized(8, 2);
  long long cut_total = 0, evaluated_on = 0, evaluated_off = 0;
  for (std::uint64_t seed = 1; seed <= static_cast<std::uint64_t>(frames); ++seed) {
    SCOPED_TRACE(::testing::Message() << "seed " << seed);
    FrameInput in = RoomScene(seed);
    in.config.candidates = 400;
    WallStage w1(6.0, 0.46), w2(6.0, 0.46);
    in.config.prune = true;
    const FrameResult on = PlanFrame(in, w1, kernels::Backend::kSimd).value();
    in.config.prune = false;
    const FrameResult off = PlanFrame(in, w2, kernels::Backend::kSimd).value();
    ASSERT_TRUE(on.best && off.best);
    EXPECT_EQ(on.best->id, off.best->id);
    EXPECT_TRUE(SameBits(on.best->c_tot, off.best->c_tot));
    EXPECT_TRUE(SameBits(on.best->c_perc, off.best->c_perc));
    EXPECT_EQ(off.counters.perception_cut(), 0);
    ExpectCountersAddUp(on.counters);
    cut_total += on.counters.perception_cut();
    evaluated_on += on.counters.evaluated();
    evaluated_off += off.counters.evaluated();
  }
  EXPECT_GT(cut_total, 0);
  std::printf("cut: %lld candidates cut short in the perception cost; evaluated to the end %lld (prune on) vs %lld (off)\n",
              cut_total, evaluated_on, evaluated_off);
}

// Brute force over the same candidate set (regenerated from the per-batch seeds): with
// k_perc = 0 the choice is the feasible, collision-free candidate with the lowest c_speed.
TEST(FramePlanner, WithoutPerceptionChoosesTheFastestCandidateTowardsTheGoal) {
  for (std::uint64_t seed = 3; seed <= 6; ++seed) {
    FrameInput in = RoomScene(seed);
    in.config.candidates = 256;
    in.config.k_perc = 0.0;
    WallStage wall(4.5, 0.46);
    const FrameResult r = PlanFrame(in, wall).value();
    ASSERT_TRUE(r.best);
    double best = 1e9;
    for (std::uint64_t b = 0; b < 4; ++b) {
      core::CandidateSampler sampler(in.camera, in.state, in.config.sampling, StreamSeed(in.config.seed, b));
      for (int i = 0; i < kBatchSize; ++i) {
        const core::CandidateSample s = sampler.Next();
        const core::Trajectory tr = sampler.Build(s);
        if (core::MaxSpeed(tr) > in.config.v_max) continue;
        if (core::CheckInputFeasibility(tr, in.config.limits) != core::InputFeasibility::kFeasible) continue;
        if (WallStage::MaxX(tr) + 0.46 >= 4.5) continue;
        best = std::min(best, kernels::SpeedCost(tr, in.goal));
      }
    }
    EXPECT_EQ(r.best->c_speed, best) << "seed " << seed;
    EXPECT_EQ(r.best->c_tot, r.best->c_speed);
  }
}

double MeanBodyRate(const Choice& c, const core::Vec3& goal, double hold_radius) {
  const core::Trajectory tr = c.trajectory();
  const core::YawProfile yaw(tr, goal, c.yaw0.angle, hold_radius);
  double sum = 0.0;
  const int n = 100;
  for (int i = 0; i <= n; ++i) sum += core::EvaluateFlat(tr, yaw, c.T * i / n).omega.norm();
  return sum / (n + 1);
}

// The paper's claim at the planning level (issue: scheduler): in the dark the choice is gentler.
// Ten seeded rooms with 60 features (sparse texture), 2,000 fixed candidates each, chosen at
// 0.05 ms and at 20 ms exposure: the 20 ms choice must have both a lower mean body rate and a
// lower mean speed on at least 8 of them. Measured: 9 of 10, mean speed 2.58 -> 2.09 m/s, mean
// body rate 1.74 -> 0.92 rad/s. The effect shrinks as texture grows (the blur penalty is a share
// of a smaller c_perc): 9/10 with 40-80 features, 6/10 with 100, 5/10 with 150
// (docs/results/paper_comparison.md, "Exposure adaptation of one planning frame").
// The scalar (float64) backend keeps the count independent of the machine's SIMD width.
TEST(FramePlanner, LongerExposureChoosesGentlerTrajectories) {
  int gentler = 0;
  double sum_speed_b = 0, sum_speed_d = 0, sum_rate_b = 0, sum_rate_d = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    FrameInput in = RoomScene(seed, 1.0, 60);
    in.config.candidates = 2000;
    in.config.threads = 2;
    WallStage w1(30.0, 0.46), w2(30.0, 0.46);
    in.camera.exposure_s = 0.05e-3;
    const FrameResult bright = PlanFrame(in, w1).value();
    in.camera.exposure_s = 20e-3;
    const FrameResult dark = PlanFrame(in, w2).value();
    ASSERT_TRUE(bright.best && dark.best);
    const double rate_b = MeanBodyRate(*bright.best, in.goal, in.config.yaw_hold_radius);
    const double rate_d = MeanBodyRate(*dark.best, in.goal, in.config.yaw_hold_radius);
    const double speed_b = (bright.best->pf - bright.best->p0).norm() / bright.best->T;
    const double speed_d = (dark.best->pf - dark.best->p0).norm() / dark.best->T;
    std::printf("seed %2llu: 0.05 ms: %.2f m/s %.2f rad/s | 20 ms: %.2f m/s %.2f rad/s\n",
                static_cast<unsigned long long>(seed), speed_b, rate_b, speed_d, rate_d);
    gentler += (rate_d < rate_b && speed_d < speed_b) ? 1 : 0;
    sum_speed_b += speed_b;
    sum_speed_d += speed_d;
    sum_rate_b += rate_b;
    sum_rate_d += rate_d;
  }
  std::printf("strictly gentler in the dark on %d of 10 scenes; mean speed %.2f -> %.2f m/s, mean rate %.2f -> %.2f rad/s\n",
              gentler, sum_speed_b / 10, sum_speed_d / 10, sum_rate_b / 10, sum_rate_d / 10);
  EXPECT_GE(gentler, 8);
  EXPECT_LT(sum_speed_d, sum_speed_b);
  EXPECT_LT(sum_rate_d, sum_rate_b);
}

// --- time (frame_clock.h) ---------------------------------------------------------------
// On a FakeClock that moves only by what a ChargedStage charges (125 µs a collision check: a
// power of two of a millisecond, so every sum of them is exact in a double), budget mode's stops
// are counts of work, asserted exactly. One thread (RoomScene's) decides in a fixed order; the
// speed cost alone (k_perc 0) has no perception groups; pruning off sends every feasible lane to
// the collision check (with it on, a run of fully pruned batches would make no check, and the
// fake time would not move).

using std::chrono::microseconds;
using std::chrono::milliseconds;
using testing::ChargedStage;
using testing::FakeClock;

constexpr microseconds kCheckCost{125};

FrameInput ChargedScene(double budget_ms) {
  FrameInput in = RoomScene(5);
  in.config.k_perc = 0.0;
  in.config.prune = false;
  in.config.budget_ms = budget_ms;
  return in;
}

long long CollisionChecked(const Counters& c) { return c.colliding() + c.perception_degenerate() + c.evaluated(); }

// One frame planned on a fresh FakeClock through a ChargedStage (kCheckCost a check, verify_cost
// a verification) that cancels during its cancel_at-th check (0: never).
struct ChargedRun {
  FrameResult frame;
  long long checks = 0, verifications = 0;
  double cancelled_at_ms = 0.0;  // fake time from the start
};
ChargedRun PlanCharged(const FrameInput& in, double margin_ms, long long cancel_at = 0,
                       microseconds verify_cost = microseconds(0)) {
  FakeClock clock;
  ChargedStage stage(&clock, kCheckCost, verify_cost);
  std::atomic<bool> cancel{false};
  if (cancel_at > 0) stage.CancelAt(cancel_at, &cancel);
  ChargedRun run{PlanFrame(in, stage, kernels::Backend::kScalar, clock.now(), margin_ms, {&clock, &cancel}).value()};
  run.checks = stage.checks();
  run.verifications = stage.verifications();
  run.cancelled_at_ms = testing::Ms(stage.cancelled_at() - FakeClock::time_point{});
  return run;
}

TEST(FramePlannerClock, BudgetModeStopsAtTheFirstCheckPastTheDeadline) {
  // Budget 10 ms, margin 2.5 ms: the deadline is 7.5 ms after the start. The 60th check ends
  // there, and the clock check before the 61st stops the search.
  const ChargedRun run = PlanCharged(ChargedScene(10.0), 2.5);
  const Counters& c = run.frame.counters;
  EXPECT_EQ(run.checks, 60);
  EXPECT_EQ(CollisionChecked(c), 60);  // each one decided and counted
  EXPECT_TRUE(c.deadline_hit);
  ExpectCountersAddUp(c);
  // A clock check before each batch and before each collision check, the last one past the deadline.
  EXPECT_EQ(c.deadline_checks, c.batches + 61);
  EXPECT_FALSE(c.cancelled);
  // Nothing but the checks costs time on this clock: the collision stage's time is the frame's.
  EXPECT_EQ(c.stage_ms.collision_ms, 7.5);
  EXPECT_EQ(c.stage_ms.total_ms, 7.5);
  EXPECT_EQ(c.finalize_ms, 0.0);
  EXPECT_EQ(c.overrun_ms, 0.0);
  ASSERT_TRUE(run.frame.best.has_value());
}

TEST(FramePlannerClock, BudgetModeStopsTheSearchTheMarginBeforeTheBudget) {
  for (const double margin_ms : {0.0, 2.5, 5.0, 9.0, 9.5}) {
    SCOPED_TRACE(::testing::Message() << "margin " << margin_ms << " ms");
    const ChargedRun run = PlanCharged(ChargedScene(10.0), margin_ms);
    // BudgetMs keeps at least 1 ms for the search: a 9.5 ms margin leaves 1 ms, not 0.5.
    const double search_ms = std::max(1.0, 10.0 - margin_ms);
    EXPECT_EQ(BudgetMs(ChargedScene(10.0).config, margin_ms), search_ms);
    EXPECT_EQ(run.checks, static_cast<long long>(search_ms / 0.125));
    EXPECT_EQ(run.frame.counters.stage_ms.total_ms, search_ms);
  }
}

// What follows the search (here the safety net's verification of the choice, 1.5 ms) is the
// finalize time; past the frame budget it is the overrun; MeasuredMargin turns it into the next
// frame's margin, which moves that frame's deadline.
TEST(FramePlannerClock, TheMeasuredMarginMovesTheNextFramesDeadline) {
  const FrameInput in = ChargedScene(10.0);
  MeasuredMargin margin;
  ASSERT_EQ(margin.ms(), kDefaultMarginMs);
  for (int frame = 0; frame < 3; ++frame) {
    SCOPED_TRACE(::testing::Message() << "frame " << frame);
    const ChargedRun run = PlanCharged(in, margin.ms(), 0, microseconds(1500));
    const Counters& c = run.frame.counters;
    // The first frame searches 10 − 5 ms (the default margin), the next ones 10 − (1.5 × 1.5 +
    // 0.5) = 7.25 ms: 40 checks, then 58.
    const double search_ms = frame == 0 ? 5.0 : 7.25;
    EXPECT_EQ(run.checks, frame == 0 ? 40 : 58);
    EXPECT_EQ(run.verifications, 1);
    EXPECT_EQ(c.finalize_ms, 1.5);
    EXPECT_EQ(c.stage_ms.verify_ms, 1.5);
    EXPECT_EQ(c.stage_ms.total_ms, search_ms + 1.5);
    EXPECT_EQ(c.overrun_ms, 0.0);
    margin.Observe(c.finalize_ms);
    EXPECT_EQ(margin.ms(), 1.5 * 1.5 + 0.5);
  }
  // A safety net slower than the margin: the frame returns that much past its budget.
  const Counters slow = PlanCharged(in, 2.5, 0, microseconds(4000)).frame.counters;
  EXPECT_EQ(slow.stage_ms.total_ms, 7.5 + 4.0);
  EXPECT_EQ(slow.overrun_ms, 1.5);
  EXPECT_EQ(slow.finalize_ms, 4.0);
}

// Two workers on the fake clock: a check that read the clock before the deadline may begin
// after the other worker's check took the time past it, never more than one per other worker.
TEST(FramePlannerClock, TwoWorkersStartAtMostOneCheckEachAfterTheDeadline) {
  FrameInput in = ChargedScene(10.0);
  in.config.threads = 2;
  in.config.safety_net = false;  // no verifier build on the calling thread: both workers search
  const ChargedRun run = PlanCharged(in, 2.5);
  EXPECT_GE(run.checks, 60);
  EXPECT_LE(run.checks, 60 + 1);
  EXPECT_EQ(CollisionChecked(run.frame.counters), run.checks);
  ExpectCountersAddUp(run.frame.counters);
  EXPECT_TRUE(run.frame.counters.deadline_hit);
  EXPECT_FALSE(run.frame.counters.cancelled);
}

// A cancellation raised during the 10th collision check (a far deadline: 1 s) is noticed by
// the clock check before the 11th: the search stops within one check's work (0.125 ms), and the
// frame returns the best of what it decided.
TEST(FramePlannerClock, BudgetModeStopsBeforeTheNextCheckAfterACancellation) {
  const ChargedRun run = PlanCharged(ChargedScene(1000.0), 2.5, /*cancel_at=*/10);
  EXPECT_EQ(run.checks, 10);
  EXPECT_EQ(CollisionChecked(run.frame.counters), 10);
  EXPECT_TRUE(run.frame.counters.cancelled);
  EXPECT_EQ(run.cancelled_at_ms, 1.25);
  EXPECT_EQ(run.frame.counters.stage_ms.total_ms, 1.25);  // no work after it on this clock
  ASSERT_TRUE(run.frame.best.has_value());
}

// deadline_hit says that the deadline stopped the search, not that the frame ran in budget
// mode: a frame that a cancellation stopped long before its deadline did not hit it, and one
// stopped by the deadline was not cancelled.
TEST(FramePlannerClock, DeadlineHitIsFalseWhenACancellationStoppedTheSearch) {
  const Counters cancelled = PlanCharged(ChargedScene(1000.0), 2.5, /*cancel_at=*/10).frame.counters;
  EXPECT_TRUE(cancelled.cancelled);
  EXPECT_FALSE(cancelled.deadline_hit);
  const Counters timed_out = PlanCharged(ChargedScene(10.0), 2.5).frame.counters;
  EXPECT_TRUE(timed_out.deadline_hit);
  EXPECT_FALSE(timed_out.cancelled);
}

// With the perception cost, the survivors of the collision check wait for a group of 16: a
// cancellation during the 16th check is noticed before that group's perception call, and the
// lanes it would have decided are not counted (they were never decided).
TEST(FramePlannerClock, ACancellationIsNoticedBeforeTheNextPerceptionGroup) {
  FrameInput in = ChargedScene(1000.0);
  in.config.k_perc = 100.0;
  const ChargedRun run = PlanCharged(in, 2.5, /*cancel_at=*/16);
  const Counters& c = run.frame.counters;
  EXPECT_EQ(run.checks, 16);
  EXPECT_TRUE(c.cancelled);
  EXPECT_EQ(CollisionChecked(c), 0);
  EXPECT_EQ(c.stage_ms.perception_ms, 0.0);
  EXPECT_EQ(c.generated(), c.infeasible());  // only lanes the head decided
  ExpectCountersAddUp(c);
  EXPECT_FALSE(run.frame.best.has_value());
}

// Deterministic mode reads the flag before each batch: a cancellation during batch 1 lets that
// batch finish, and the frame returns after two batches of its three.
TEST(FramePlannerClock, DeterministicModeStopsAtTheNextBatchAfterACancellation) {
  FrameInput in = ChargedScene(0.0);
  in.config.candidates = 192;
  const Counters c = PlanCharged(in, 2.5, /*cancel_at=*/70).frame.counters;  // batch 0 has fewer than 70 feasible lanes
  EXPECT_TRUE(c.cancelled);
  EXPECT_FALSE(c.deadline_hit);
  EXPECT_EQ(c.batches, 2);
  EXPECT_EQ(c.generated(), 128);
  ExpectCountersAddUp(c);
}

// The real-time smoke test of budget mode: the steady clock, two workers, the pyramid-free wall
// stage. The search cannot stop before the deadline (it stops on a clock reading past it), so
// the frame's time is at least BudgetMs; the upper bound only catches a search that ignores the
// deadline (a loaded machine stretches what follows it: docs/scheduler.md, "Overrun").
TEST(FramePlanner, RealTimeSmokeTestBudgetMode) {
  FrameInput in = RoomScene(5);
  in.config.budget_ms = 100.0;
  in.config.threads = 2;
  WallStage wall(5.0, 0.46);
  const FrameResult r = PlanFrame(in, wall).value();
  EXPECT_TRUE(r.counters.deadline_hit);
  EXPECT_FALSE(r.counters.cancelled);
  EXPECT_GT(r.counters.generated(), 0);
  ExpectCountersAddUp(r.counters);
  EXPECT_GE(r.counters.stage_ms.total_ms, BudgetMs(in.config));
  EXPECT_LT(r.counters.stage_ms.total_ms, 5000.0);
  EXPECT_GT(r.counters.deadline_checks, r.counters.batches);
}

// The real-time smoke test of deterministic mode: the steady clock; the fixed count, whatever
// the time; no deadline.
TEST(FramePlanner, RealTimeSmokeTestDeterministicMode) {
  FrameInput in = RoomScene(5);
  in.config.candidates = 300;
  in.config.threads = 2;
  WallStage wall(5.0, 0.46);
  const FrameResult r = PlanFrame(in, wall).value();
  EXPECT_EQ(r.counters.generated(), 300);
  EXPECT_FALSE(r.counters.deadline_hit);
  EXPECT_FALSE(r.counters.cancelled);
  EXPECT_EQ(r.counters.deadline_checks, 0);
  EXPECT_GT(r.counters.stage_ms.total_ms, 0.0);
  EXPECT_EQ(r.counters.overrun_ms, 0.0);
  ASSERT_TRUE(r.best.has_value());
}

TEST(FramePlanner, ReportsNoChoiceWhenEverythingCollides) {
  FrameInput in = RoomScene(8);
  in.config.candidates = 64;
  WallStage wall(0.3, 0.46);  // the vehicle is already inside the inflated wall
  const FrameResult r = PlanFrame(in, wall).value();
  EXPECT_FALSE(r.best.has_value());
  EXPECT_EQ(r.counters.colliding() + r.counters.infeasible(), 64);
}

// Free space whose independent verification rejects the first trajectory it is shown: the
// safety net must fall back to the next best and count it.
class RejectFirstVerification final : public CollisionStage {
 public:
  bool IsFree(const core::Trajectory&, std::uint64_t) override { return true; }
  bool Verify(const core::Trajectory&) override { return ++verified_ > 1; }
  long long pyramids() const override { return 0; }

 private:
  int verified_ = 0;
};

TEST(FramePlanner, SafetyNetFallsBackToTheNextBestAndCountsIt) {
  FrameInput in = RoomScene(4);
  in.config.candidates = 128;
  NoCollisionStage free_space;
  const FrameResult plain = PlanFrame(in, free_space).value();
  RejectFirstVerification rejecting;
  const FrameResult netted = PlanFrame(in, rejecting).value();
  ASSERT_TRUE(plain.best && netted.best);
  EXPECT_EQ(netted.counters.safety_net_rejections, 1);
  EXPECT_NE(netted.best->id, plain.best->id);
  EXPECT_GE(netted.best->c_tot, plain.best->c_tot);
}

// A verifier whose preparation takes 60 ms of a FakeClock (as the 640×480 Embree mesh takes a
// while), whose collision checks cost 125 µs of it each, and whose Verify asks whether it was
// prepared. With beside_a_check the preparation also lasts, in real time, until a collision
// check from another thread has begun while it runs (30 s at most, then it gives up and the
// test fails): a search that runs beside it ends that wait, one that does not never does. The
// deadline is on the fake clock, which neither the wait nor the checks before it move, so
// however late the other worker starts it still finds the deadline ahead of it.
class PreparedVerifierStage final : public CollisionStage {
 public:
  PreparedVerifierStage(FakeClock* clock, bool beside_a_check) : clock_(clock), beside_a_check_(beside_a_check) {}
  bool IsFree(const core::Trajectory&, std::uint64_t) override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (preparing_ && std::this_thread::get_id() != preparer_) ++checks_during_preparation_;
    }
    changed_.notify_all();
    // The checks before the preparation began are free, so that the deadline is still ahead
    // when it begins, however the threads were scheduled.
    if (prepared_ > 0) clock_->Advance(kCheckCost);
    return true;
  }
  double PrepareVerifier() override {  // once, as the interface asks; later calls return 0
    if (prepared_++ > 0) return 0.0;
    std::unique_lock<std::mutex> lock(mutex_);
    preparing_ = true;
    preparer_ = std::this_thread::get_id();
    if (beside_a_check_)
      changed_.wait_for(lock, std::chrono::seconds(30), [&] { return checks_during_preparation_ > 0; });
    preparing_ = false;
    clock_->Advance(milliseconds(60));
    return 60.0;
  }
  bool Verify(const core::Trajectory&) override {
    if (prepared_ == 0) unprepared_verify_ = true;
    return true;
  }
  long long pyramids() const override { return 0; }
  int checks_during_preparation() {
    std::lock_guard<std::mutex> lock(mutex_);
    return checks_during_preparation_;
  }
  std::atomic<int> prepared_{0};
  bool unprepared_verify_ = false;

 private:
  FakeClock* clock_;
  const bool beside_a_check_;
  std::mutex mutex_;
  std::condition_variable changed_;
  bool preparing_ = false;
  std::thread::id preparer_;
  int checks_during_preparation_ = 0;
};

TEST(FramePlanner, BudgetModeBuildsTheVerifierOnOneWorkerWhileTheOthersSearch) {
  if (std::thread::hardware_concurrency() < 2) GTEST_SKIP() << "one hardware thread: no worker runs beside";
  FrameInput in = RoomScene(6);
  in.config.budget_ms = 100.0;  // on the fake clock: 60 ms of preparation, then 35 ms of search
  in.config.threads = 2;
  // 1 ns a reading: the wait for the other worker to start (at most 2 ms of the frame's clock)
  // ends even where no worker ever comes.
  FakeClock clock(std::chrono::nanoseconds(1));
  PreparedVerifierStage stage(&clock, /*beside_a_check=*/true);
  const FrameResult r = PlanFrame(in, stage, kernels::Backend::kScalar, clock.now(), kDefaultMarginMs, {&clock}).value();
  EXPECT_EQ(stage.prepared_, 2);  // by the search, then by the safety net, which finds it built
  EXPECT_FALSE(stage.unprepared_verify_);
  EXPECT_GT(stage.checks_during_preparation(), 0);  // the other worker searched meanwhile
  EXPECT_EQ(r.counters.stage_ms.verifier_build_ms, 60.0);
  EXPECT_TRUE(r.counters.deadline_hit);
  ASSERT_TRUE(r.best);
}

TEST(FramePlanner, DeterministicModePreparesTheVerifierOnceBeforeTheSafetyNet) {
  FrameInput in = RoomScene(6);
  in.config.candidates = 128;
  FakeClock clock;
  PreparedVerifierStage stage(&clock, /*beside_a_check=*/false);
  const FrameResult r = PlanFrame(in, stage).value();
  EXPECT_EQ(stage.prepared_, 1);
  EXPECT_FALSE(stage.unprepared_verify_);
  EXPECT_EQ(r.counters.stage_ms.verifier_build_ms, 60.0);
  ASSERT_TRUE(r.best);
}

TEST(FramePlanner, WithoutTheSafetyNetTheVerifierIsNeverBuiltNorAsked) {
  FrameInput in = RoomScene(6);
  in.config.candidates = 128;
  in.config.safety_net = false;
  FakeClock clock;
  PreparedVerifierStage stage(&clock, /*beside_a_check=*/false);
  RejectFirstVerification rejecting;
  const FrameResult r = PlanFrame(in, stage).value();
  const FrameResult unverified = PlanFrame(in, rejecting).value();
  EXPECT_EQ(stage.prepared_, 0);
  EXPECT_EQ(r.counters.stage_ms.verifier_build_ms, 0.0);
  ASSERT_TRUE(r.best && unverified.best);
  EXPECT_EQ(unverified.counters.safety_net_rejections, 0);
  EXPECT_EQ(unverified.best->id, r.best->id);
}

// The goal 2 m ahead, nearer than most sampled end points: the goal candidates let the planner
// end at it; without them no sampled candidate comes within the 0.3 m tolerance; and the other
// candidates are the same either way.
TEST(FramePlanner, GoalCandidatesEndAtAGoalWithinReach) {
  FrameInput in = RoomScene(7, 0.0);
  in.goal = in.state.p + core::Vec3(2.0, 0.2, 0.0);
  in.config.candidates = 256;
  in.record_candidates = true;
  NoCollisionStage free_space;
  const FrameResult with = PlanFrame(in, free_space).value();
  in.config.goal_candidates = 0;
  const FrameResult without = PlanFrame(in, free_space).value();
  ASSERT_TRUE(with.best && without.best);
  EXPECT_LT(with.best->id, 8u);
  EXPECT_EQ(with.best->pf, in.goal);
  EXPECT_GT((without.best->pf - in.goal).norm(), in.config.goal_tolerance);
  ASSERT_EQ(with.candidates.size(), without.candidates.size());
  for (std::size_t i = 8; i < with.candidates.size(); ++i) EXPECT_EQ(with.candidates[i].pf, without.candidates[i].pf);
  // Out of reach (beyond depth_range[1]), nothing changes.
  in.goal = in.state.p + core::Vec3(6.0, 0.0, 0.0);
  in.config.goal_candidates = 8;
  const FrameResult far = PlanFrame(in, free_space).value();
  for (const auto& c : far.candidates) EXPECT_NE(c.pf, in.goal);
}

// A recorded candidate carries the c_tot it was ranked by when it was evaluated, NaN otherwise:
// the choice's record holds the choice's cost, and no evaluated one is cheaper.
TEST(FramePlanner, RecordsTheCostOfEachEvaluatedCandidate) {
  FrameInput in = RoomScene(9, 1.0);
  in.config.candidates = 256;
  in.record_candidates = true;
  WallStage wall(8.0, 0.46);
  const FrameResult r = PlanFrame(in, wall).value();
  ASSERT_TRUE(r.best.has_value());
  ASSERT_EQ(static_cast<long long>(r.candidates.size()), r.counters.generated());
  long long evaluated = 0;
  bool found_best = false;
  for (const CandidateRecord& c : r.candidates) {
    if (c.stage != core::Stage::kEvaluated) {
      EXPECT_TRUE(std::isnan(c.c_tot)) << "candidate " << c.id << " " << core::ToString(c.stage);
      continue;
    }
    ++evaluated;
    ASSERT_TRUE(std::isfinite(c.c_tot)) << "candidate " << c.id;
    EXPECT_GE(c.c_tot, r.best->c_tot) << "candidate " << c.id;
    if (c.id == r.best->id) {
      found_best = true;
      EXPECT_EQ(c.c_tot, r.best->c_tot);
    }
  }
  EXPECT_TRUE(found_best);
  EXPECT_EQ(evaluated, r.counters.evaluated());
  EXPECT_GT(evaluated, 0);
}

// A fronto-parallel wall at wall_depth filling the view; speed cost only, the goal behind it.
// The oracle is the wall itself: an end point's clearance is wall_depth − its depth. Returns
// the chosen end point's clearance (−1: no choice).
double ChosenEndClearance(double wall_depth, double rest_clearance, FrameResult* out) {
  FrameInput in = RoomScene(21, 0.0);
  in.camera = testing::RappidsPlanningCamera();
  in.config.k_perc = 0.0;
  in.config.candidates = 512;
  in.config.rest_clearance = rest_clearance;
  const core::DepthImage wall =
      testing::SceneFromFunction(in.camera, [&](int, int) { return static_cast<float>(wall_depth); });
  auto stage = FrameCollisionStage::Create(wall, in.camera, in.state, in.config).value();
  *out = PlanFrame(in, *stage).value();
  if (!out->best) return -1.0;
  const core::Vec3 pf_C = stage->R_WC().transpose() * (out->best->pf - stage->t_WC());
  return wall_depth - pf_C.z();
}

TEST(FramePlanner, RoomToRestPrefersEndPointsWithClearance) {
  FrameResult tight, roomy;
  const double r_plan = core::PlannerConfig{}.radius_plan;
  // Without it, the fastest end point is as near the wall as the planning sphere allows.
  const double without = ChosenEndClearance(3.0, 0.0, &tight);
  ASSERT_TRUE(tight.best);
  EXPECT_LT(without, r_plan + 0.4);
  EXPECT_GE(without, r_plan);
  // With 0.4 m, it stops at least radius_plan + 0.4 from the wall, at a plain c_tot.
  const double with = ChosenEndClearance(3.0, 0.4, &roomy);
  ASSERT_TRUE(roomy.best);
  EXPECT_GE(with, r_plan + 0.4);
  EXPECT_EQ(roomy.best->c_tot, roomy.best->c_speed);
  EXPECT_GT(roomy.best->c_speed, tight.best->c_speed);  // it gives up some progress for the room
}

TEST(FramePlanner, RoomToRestIsACostNotARejection) {
  // Wall at 2.2 m: every free end point (depth ≤ 1.74 m) lies within radius_plan + 0.4 of it.
  FrameResult r;
  const double clearance = ChosenEndClearance(2.2, 0.4, &r);
  ASSERT_TRUE(r.best);
  EXPECT_LT(clearance, core::PlannerConfig{}.radius_plan + 0.4);
  EXPECT_DOUBLE_EQ(r.best->c_tot, r.best->c_speed + core::PlannerConfig{}.rest_cost);
}

}  // namespace
}  // namespace paplan::scheduler

