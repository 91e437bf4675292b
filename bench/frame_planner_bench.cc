// End-to-end planning frames (issue: scheduler): a 640×480 depth image of an open scene (a
// ground plane and a far wall, analytic), 150 features, FrameCollisionStage + PlanFrame.
// Each benchmark prints one JSON line with the per-frame counters and the p50/p99 frame time;
// the frame's clock starts after the depth mesh and pyramid set are built (their time is
// reported separately as setup_ms).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <vector>

#include "paplan/core/flatness.h"
#include "paplan/scheduler/frame_collision.h"
#include "paplan/scheduler/frame_planner.h"

namespace {

using paplan::core::Vec3;
namespace core = paplan::core;
namespace scheduler = paplan::scheduler;

// Depth along the optical axis of the ground z = 0 and a wall x = 25 m, seen from (0, 0, 1.5)
// looking along +x (the default forward mount).
core::DepthImage OpenSceneDepth(const core::Camera& cam) {
  std::vector<float> d(static_cast<std::size_t>(cam.width) * cam.height);
  const double h = 1.5, wall = 25.0;
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      const Vec3 ray_c = cam.Deproject(u, v, 1.0);          // Z = 1 in the camera frame
      const Vec3 ray_w = cam.R_BC * ray_c;                  // body = world here
      double z = wall / ray_w.x();                          // hits the wall at depth z
      if (ray_w.z() < 0.0) z = std::min(z, h / -ray_w.z());  // or the ground first
      d[static_cast<std::size_t>(v) * cam.width + u] = static_cast<float>(z);
    }
  return core::DepthImage::FromMetres(cam.width, cam.height, d, core::DepthPolicy{});
}

scheduler::FrameInput OpenScene(std::uint64_t seed) {
  scheduler::FrameInput in;
  in.state.p = Vec3(0.0, 0.0, 1.5);
  in.state.v = Vec3(1.0, 0.0, 0.0);
  in.state.R_WB = core::AttitudeFromAcceleration(in.state.a, 0.0);
  in.goal = Vec3(30.0, 0.0, 1.5);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 150; ++i)
    in.features.emplace_back(i % 2 ? 25.0 : 3.0 + 20.0 * u(rng), -8.0 + 16.0 * u(rng), i % 2 ? 4.0 * u(rng) : 0.0);
  in.config.seed = seed;
  return in;
}

double Percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

void RunFrames(benchmark::State& state, bool prune, double budget_ms, int threads) {
  const core::Camera cam;  // 640×480, f = 386
  const core::DepthImage depth = OpenSceneDepth(cam);
  std::vector<double> frame_ms, setup_ms, overrun_ms;
  long long generated = 0, evaluated = 0, pruned = 0, frames = 0;
  std::uint64_t seed = 1;
  for (auto _ : state) {
    scheduler::FrameInput in = OpenScene(seed++);
    in.camera = cam;
    in.config.prune = prune;
    in.config.budget_ms = budget_ms;
    in.config.threads = threads;
    state.PauseTiming();
    const auto t0 = std::chrono::steady_clock::now();
    auto stage = scheduler::FrameCollisionStage::Create(depth, cam, in.state, in.config, false);
    setup_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    state.ResumeTiming();
    const auto r = scheduler::PlanFrame(in, **stage, paplan::kernels::FastestBackend());
    benchmark::DoNotOptimize(r);
    frame_ms.push_back(r->counters.stage_ms.total_ms);
    overrun_ms.push_back(r->counters.overrun_ms);
    generated += r->counters.generated;
    evaluated += r->counters.evaluated;
    pruned += r->counters.pruned;
    ++frames;
  }
  state.SetItemsProcessed(evaluated);
  state.counters["evaluated_per_frame"] = static_cast<double>(evaluated) / frames;
  state.counters["generated_per_frame"] = static_cast<double>(generated) / frames;
  std::printf(
      "{\"bench\": \"frame\", \"depth\": \"640x480\", \"features\": 150, \"threads\": %d, \"budget_ms\": %.1f, "
      "\"prune\": %s, \"frames\": %lld, \"generated_per_frame\": %.0f, \"evaluated_per_frame\": %.0f, "
      "\"pruned_per_frame\": %.0f, \"frame_ms_p50\": %.2f, \"frame_ms_p99\": %.2f, \"overrun_ms_p99\": %.3f, "
      "\"setup_ms_p50\": %.1f}\n",
      threads, budget_ms, prune ? "true" : "false", frames, static_cast<double>(generated) / frames,
      static_cast<double>(evaluated) / frames, static_cast<double>(pruned) / frames, Percentile(frame_ms, 0.5),
      Percentile(frame_ms, 0.99), Percentile(overrun_ms, 0.99), Percentile(setup_ms, 0.5));
}

void BM_Frame_OpenScene_NoPrune(benchmark::State& state) { RunFrames(state, false, 60.0, 2); }
void BM_Frame_OpenScene_Prune(benchmark::State& state) { RunFrames(state, true, 60.0, 2); }
BENCHMARK(BM_Frame_OpenScene_NoPrune)->Unit(benchmark::kMillisecond)->Iterations(20)->UseRealTime();
BENCHMARK(BM_Frame_OpenScene_Prune)->Unit(benchmark::kMillisecond)->Iterations(20)->UseRealTime();

}  // namespace
