// The perception engine per backend: BM_PerceptionCost_<Backend>/features:F/samples:N.
//
// One iteration evaluates one pre-generated batch of kCandidates candidates, each with exactly N
// samples (T = N Δt), against F features; kScenes such scenes are cycled so that the inputs are
// not always in cache. Items = visible feature-poses (visible feature × sample pairs), counted
// once per scene with the reference, so the rate reads in feature-poses/s.
// BM_InformationAxis_* time the three vectorisation axes of the SIMD information kernel alone on
// the same scenes (docs/kernels.md).
#include <benchmark/benchmark.h>
#include <hwy/aligned_allocator.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "paplan/kernels/perception_engine.h"
#include "information_axis.h"
#include "paplan/kernels/perception_simd.h"

namespace {

using paplan::core::Vec3;
namespace core = paplan::core;
namespace kernels = paplan::kernels;

constexpr int kScenes = 8;
constexpr int kCandidates = 16;

struct Scene {
  core::Camera camera;
  core::PerceptionConfig perception;
  std::vector<Vec3> features;
  core::CandidateBatch batch;
  long long visible = 0;  // feature-poses
};

// Forward candidates from a moving vehicle through a room-sized cloud of features, at the
// indoor exposure; T = N Δt so that every candidate has exactly N samples.
std::vector<Scene> MakeScenes(int n_features, int n_samples) {
  std::vector<Scene> scenes(kScenes);
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto U = [&](double lo, double hi) { return lo + (hi - lo) * u(rng); };
  for (Scene& s : scenes) {
    const Vec3 p0(U(-1, 1), U(-1, 1), 1.5);
    const Vec3 goal = p0 + Vec3(10.0, 0.0, 0.0);
    s.batch.Reset(goal);
    const double T = n_samples * s.perception.sample_dt;
    for (int i = 0; i < kCandidates; ++i)
      s.batch.Add(p0, Vec3(U(0.5, 2.0), U(-0.3, 0.3), 0.0), Vec3::Zero(),
                  p0 + Vec3(U(1.5, 4.0), U(-1.5, 1.5), U(-0.5, 0.5)), T, 0.0, static_cast<std::uint64_t>(i));
    for (int k = 0; k < n_features; ++k) s.features.push_back(p0 + Vec3(U(0.5, 12.0), U(-5, 5), U(-2.5, 2.5)));
    auto ref = kernels::MakePerceptionEngine(kernels::Backend::kScalar);
    core::CandidateBatch b = s.batch;
    kernels::PerceptionDetail detail;
    if (!(*ref)->SetScene(s.camera, s.perception, s.features).ok() || !(*ref)->EvaluatePending(&b, &detail).ok())
      std::abort();
    for (const auto& sc : detail.samples) s.visible += sc.visible;
  }
  return scenes;
}

void RunEngine(benchmark::State& state, kernels::Backend backend) {
  auto engine = kernels::MakePerceptionEngine(backend);
  if (!engine.ok()) {
    state.SkipWithError(engine.status().message().c_str());
    return;
  }
  std::vector<Scene> scenes = MakeScenes(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  int lanes[kCandidates];
  for (int i = 0; i < kCandidates; ++i) lanes[i] = i;
  long long items = 0;
  std::size_t k = 0;
  for (auto _ : state) {
    Scene& s = scenes[k];
    k = (k + 1) % scenes.size();
    if (!(*engine)->SetScene(s.camera, s.perception, s.features).ok()) std::abort();
    // All lanes, whatever a previous iteration set their stage to.
    if (!(*engine)->Evaluate(&s.batch, lanes, kCandidates).ok()) std::abort();
    benchmark::DoNotOptimize(s.batch.c_perc());
    benchmark::ClobberMemory();
    items += s.visible;
  }
  state.SetItemsProcessed(items);
  long long visible = 0;
  for (const Scene& s : scenes) visible += s.visible;
  // Share of feature × sample pairs that are visible: the work the compaction skips is the rest.
  state.counters["visible_fraction"] = static_cast<double>(visible) /
      (static_cast<double>(scenes.size()) * kCandidates * static_cast<double>(state.range(1) * state.range(0)));
  state.SetLabel((*engine)->description());
}

void BM_PerceptionCost_Scalar(benchmark::State& state) { RunEngine(state, kernels::Backend::kScalar); }
void BM_PerceptionCost_Simd(benchmark::State& state) { RunEngine(state, kernels::Backend::kSimd); }
void BM_PerceptionCost_Cuda(benchmark::State& state) { RunEngine(state, kernels::Backend::kCuda); }

void Sweep(benchmark::internal::Benchmark* b) {
  b->ArgNames({"features", "samples"});
  for (int f : {20, 150, 1000})
    for (int n : {5, 15, 60}) b->Args({f, n});
}
BENCHMARK(BM_PerceptionCost_Scalar)->Apply(Sweep);
BENCHMARK(BM_PerceptionCost_Simd)->Apply(Sweep);
BENCHMARK(BM_PerceptionCost_Cuda)->Apply(Sweep)->UseRealTime();

// The information kernel alone, on pre-sampled poses, per vectorisation axis: the product's
// (lanes = features, compacted) or one of the variants it was chosen over (information_axis.h),
// which must first give the product kernel's sums on the first scene.
void RunAxis(benchmark::State& state, kernels::InformationFn fn) {
  const int n_features = static_cast<int>(state.range(0)), n_samples = static_cast<int>(state.range(1));
  const kernels::SimdKernels k = kernels::SelectSimdKernels();
  std::vector<Scene> scenes = MakeScenes(n_features, n_samples);
  struct Prepared {
    kernels::FeatureBuffer features;
    std::vector<float> poses;
    std::vector<double> t;
    kernels::PoseTable pose_table;
    kernels::KernelCamera camera;
    int total;
    long long visible;
  };
  std::vector<Prepared> prepared(scenes.size());
  for (std::size_t i = 0; i < scenes.size(); ++i) {
    Scene& s = scenes[i];
    Prepared& p = prepared[i];
    const Vec3 o = s.batch.p0(0);
    p.features.Assign(s.features, o);
    p.total = kCandidates * n_samples;
    const std::size_t stride = static_cast<std::size_t>(p.total) + kernels::kFeaturePad;
    p.poses.assign(stride * kernels::kPoseFields, 0.0f);
    p.t.assign(stride, 0.0);
    p.pose_table = {p.poses.data(), stride};
    std::vector<int> lanes(kCandidates), first(kCandidates + 1);
    for (int c = 0; c <= kCandidates; ++c) first[static_cast<std::size_t>(c)] = c * n_samples;
    for (int c = 0; c < kCandidates; ++c) lanes[static_cast<std::size_t>(c)] = c;
    k.sample_poses(s.batch, lanes.data(), first.data(), kCandidates, kernels::MakeSamplingParams(s.camera, o),
                   p.pose_table, p.t.data());
    p.camera = kernels::MakeKernelCamera(s.camera);
    p.visible = s.visible;
  }
  const int max_total = kCandidates * n_samples;
  auto scratch = hwy::AllocateAligned<float>(3 * (static_cast<std::size_t>(n_features) + 2 * kernels::kFeaturePad));
  float* aligned = scratch.get();
  const std::size_t info_stride = static_cast<std::size_t>(max_total) + kernels::kFeaturePad;
  std::vector<double> info(info_stride * kernels::kInfoEntries);
  std::vector<int> visible(static_cast<std::size_t>(max_total));
  {
    const Prepared& p = prepared.front();
    std::vector<double> want(info.size());
    std::vector<int> want_visible(visible.size());
    k.information(p.camera, p.features.table(), p.pose_table, 0, p.total, aligned, want.data(), info_stride,
                  want_visible.data());
    fn(p.camera, p.features.table(), p.pose_table, 0, p.total, aligned, info.data(), info_stride, visible.data());
    for (int q = 0; q < p.total; ++q) {
      double scale = 1.0;
      for (int e = 0; e < kernels::kInfoEntries; ++e)
        scale = std::max(scale, std::fabs(want[static_cast<std::size_t>(e) * info_stride + static_cast<std::size_t>(q)]));
      bool same = visible[static_cast<std::size_t>(q)] == want_visible[static_cast<std::size_t>(q)];
      for (int e = 0; e < kernels::kInfoEntries; ++e) {
        const std::size_t at = static_cast<std::size_t>(e) * info_stride + static_cast<std::size_t>(q);
        same = same && std::fabs(info[at] - want[at]) <= 2e-5 * scale;
      }
      if (!same) {
        state.SkipWithError("the kernel's sums differ from the product kernel's");
        return;
      }
    }
  }
  long long items = 0;
  std::size_t i = 0;
  for (auto _ : state) {
    const Prepared& p = prepared[i];
    i = (i + 1) % prepared.size();
    fn(p.camera, p.features.table(), p.pose_table, 0, p.total, aligned, info.data(), info_stride, visible.data());
    benchmark::DoNotOptimize(info.data());
    benchmark::ClobberMemory();
    items += p.visible;
  }
  state.SetItemsProcessed(items);
  state.SetLabel(k.target);
}

void BM_InformationAxis_FeaturesCompacted(benchmark::State& s) { RunAxis(s, kernels::SelectSimdKernels().information); }
void BM_InformationAxis_FeaturesMasked(benchmark::State& s) { RunAxis(s, paplan::bench::MaskedInformationKernel()); }
void BM_InformationAxis_Poses(benchmark::State& s) { RunAxis(s, paplan::bench::AcrossPosesInformationKernel()); }
// The sweep plus the feature counts around the crossover of the two fastest axes.
void AxisSweep(benchmark::internal::Benchmark* b) {
  Sweep(b);
  for (int f : {32, 48, 64, 96}) b->Args({f, 15});
}
BENCHMARK(BM_InformationAxis_FeaturesCompacted)->Apply(AxisSweep);
BENCHMARK(BM_InformationAxis_FeaturesMasked)->Apply(AxisSweep);
BENCHMARK(BM_InformationAxis_Poses)->Apply(AxisSweep);

}  // namespace
