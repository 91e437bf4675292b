// SPEC §4 checks per candidate: the scalar functions (as the scheduler calls them per lane)
// against CheckFeasibilityBatch. Items = candidates. Candidates are drawn as SPEC §2
// says (core::CandidateSampler, §10 ranges) from a vehicle at 1 m/s; kBatches batches cycled.
// The second argument is the tilt limit in degrees (90: none, SPEC §4; 25: the simulator's).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <vector>

#include "paplan/core/candidate_sampler.h"
#include "paplan/kernels/batch_feasibility.h"

namespace {

namespace core = paplan::core;
namespace kernels = paplan::kernels;

constexpr int kBatches = 8;

std::vector<core::CandidateBatch> MakeBatches(int n) {
  core::Camera cam;
  core::VehicleState state;
  state.p = core::Vec3(0, 0, 1.5);
  state.v = core::Vec3(1, 0, 0);
  std::vector<core::CandidateBatch> batches;
  for (int b = 0; b < kBatches; ++b) {
    core::CandidateSampler sampler(cam, state, core::SamplingRange{}, static_cast<std::uint64_t>(b + 1));
    core::CandidateBatch batch(core::Vec3(10, 0, 1.5));
    for (int i = 0; i < n; ++i) {
      const core::CandidateSample s = sampler.Next();
      batch.Add(state.p, state.v, state.a, s.pf_W, s.T, 0.0, static_cast<std::uint64_t>(i));
    }
    batches.push_back(std::move(batch));
  }
  return batches;
}

void ResetStages(core::CandidateBatch* b) { std::fill(b->stage(), b->stage() + b->size(), core::Stage::kPending); }

kernels::FeasibilityLimits Limits(const benchmark::State& state) {
  kernels::FeasibilityLimits lim;
  lim.tilt_max = static_cast<double>(state.range(1)) * core::kPi / 180.0;
  return lim;
}

void BM_Feasibility_Scalar(benchmark::State& state) {
  auto batches = MakeBatches(static_cast<int>(state.range(0)));
  const kernels::FeasibilityLimits lim = Limits(state);
  std::size_t k = 0;
  for (auto _ : state) {
    core::CandidateBatch& b = batches[k];
    k = (k + 1) % batches.size();
    ResetStages(&b);
    for (int i = 0; i < b.size(); ++i) {
      const core::Trajectory traj = b.trajectory(i);
      if (core::MaxSpeed(traj) > lim.v_max) {
        b.stage()[i] = core::Stage::kSpeedLimit;
      } else if (core::CheckInputFeasibility(traj, lim.input) != core::InputFeasibility::kFeasible) {
        b.stage()[i] = core::Stage::kInfeasibleInput;
      } else if (!core::WithinTiltLimit(traj, lim.tilt_max)) {
        b.stage()[i] = core::Stage::kTiltLimit;
      }
    }
    benchmark::DoNotOptimize(b.stage());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}

void BM_Feasibility_Batch(benchmark::State& state) {
  auto batches = MakeBatches(static_cast<int>(state.range(0)));
  const kernels::FeasibilityLimits lim = Limits(state);
  std::size_t k = 0;
  kernels::FeasibilityCounts counts, total;
  for (auto _ : state) {
    core::CandidateBatch& b = batches[k];
    k = (k + 1) % batches.size();
    ResetStages(&b);
    kernels::CheckFeasibilityBatch(&b, lim, &counts);
    total.speed_scalar += counts.speed_scalar;
    total.input_scalar += counts.input_scalar;
    total.tilt_scalar += counts.tilt_scalar;
    benchmark::DoNotOptimize(b.stage());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
  const double scalar = static_cast<double>(total.speed_scalar + total.input_scalar + total.tilt_scalar);
  state.counters["scalar_fallback"] =
      benchmark::Counter(scalar / static_cast<double>(state.iterations() * state.range(0)));
}

BENCHMARK(BM_Feasibility_Scalar)->ArgNames({"candidates", "tilt_deg"})->Args({64, 90})->Args({64, 25});
BENCHMARK(BM_Feasibility_Batch)->ArgNames({"candidates", "tilt_deg"})->Args({64, 90})->Args({64, 25});

}  // namespace
