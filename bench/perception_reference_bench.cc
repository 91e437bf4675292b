// The float64 reference perception cost, as the baseline for the SIMD and CUDA backends.
#include <benchmark/benchmark.h>

#include <random>

#include "paplan/kernels/perception_reference.h"

namespace {

using paplan::core::Vec3;

void BM_PerceptionCost_Reference(benchmark::State& state) {
  const int n_features = static_cast<int>(state.range(0));
  const int n_samples = static_cast<int>(state.range(1));
  paplan::core::Camera cam;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Vec3> features;
  for (int i = 0; i < n_features; ++i) features.emplace_back(3.0 + 2.0 * u(rng), 2.0 * u(rng), 1.5 * u(rng));
  std::vector<paplan::kernels::PoseSample> poses(static_cast<std::size_t>(n_samples));
  for (int j = 0; j < n_samples; ++j) {
    auto& p = poses[static_cast<std::size_t>(j)];
    p.t_WB = Vec3(0.1 * j, 0.0, 0.0);
    p.v_W = Vec3(2.0, 0.3, 0.0);
    p.omega_B = Vec3(0.1, 0.2, 0.3);
  }
  long long visible = 0;
  for (auto _ : state) {
    auto r = paplan::kernels::PerceptionCostReference(poses, cam, features, 6);
    for (const auto& s : r.samples) visible += s.visible;
    benchmark::DoNotOptimize(r.c_perc);
  }
  state.SetItemsProcessed(visible);  // feature-poses
}
BENCHMARK(BM_PerceptionCost_Reference)->ArgNames({"features", "samples"})->Args({150, 15});

}  // namespace
