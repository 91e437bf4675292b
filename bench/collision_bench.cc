// Collision checking (SPEC §5): pyramid builds, the exact check timed as RAPPIDS times
// itself, the Embree verifier, and conservativeness against the pyramid budget.
//
// BM_CollisionCheck_* follow RAPPIDS's MeasureCollisionCheckingSpeed: per scene a fresh pyramid
// set with a 1.81 ms build budget checks 10,000 pre-drawn candidates; the time spent building
// pyramids is subtracted and the rest divided by the candidate count. Each benchmark iteration
// is one scene, cycled; items = trajectories, and `ns_per_check` is that per-trajectory mean.
// The RAPPIDS scenes are those of test/testing/rappids_scenes.h (160×120, f = 96.66, two 0.2 m
// bars at 1.5–3 m, max_range policy), with RAPPIDS's candidate distribution.
#include <benchmark/benchmark.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <random>

#include "paplan/core/candidate_sampler.h"
#include "paplan/core/collision_checker.h"
#include "paplan/kernels/depth_mesh.h"
#include "testing/rappids_scenes.h"
#include "testing/real_frames.h"

namespace {

using namespace paplan;
using core::Vec3;

constexpr int kCandidates = 10000;
constexpr double kBudgetSeconds = 1.81e-3;

struct BenchScene {
  core::DepthImage depth;
  core::Camera camera;
  std::vector<core::Trajectory> candidates;  // camera frame
};

core::CollisionConfig Config(double r, double budget_s) {
  core::CollisionConfig c;
  c.pyramid.radius = r;
  c.max_build_seconds = budget_s;
  return c;
}

// 16 RAPPIDS scenes (generator seed 1) with kCandidates candidates each, drawn by `draw`.
template <typename Draw>
std::vector<BenchScene> MakeRappidsScenes(Draw draw) {
  std::vector<BenchScene> out;
  testing::RappidsSceneGenerator gen(1);
  for (int s = 0; s < 16; ++s) {
    const testing::RappidsScene scene = gen.Next();
    out.push_back({scene.Depth(testing::RappidsPolicy()), scene.camera, draw(scene, s)});
  }
  return out;
}

const std::vector<BenchScene>& RappidsScenes() {
  static const std::vector<BenchScene> scenes = MakeRappidsScenes([](const testing::RappidsScene& scene, int s) {
    return scene.Candidates(kCandidates, 1000 + s, testing::RappidsSceneSpec{}.candidates);
  });
  return scenes;
}

// The same scenes with every end point in the part of the view where r = 0.46 m leaves free
// space (the field-of-view window, pyramid_builder.h): here far more candidates reach the exact
// check, which shows its cost when few are rejected at the first lookup.
const std::vector<BenchScene>& RappidsWindowScenes() {
  static const std::vector<BenchScene> scenes = MakeRappidsScenes(
      [](const testing::RappidsScene& scene, int s) { return scene.WindowCandidates(kCandidates, 2000 + s); });
  return scenes;
}

// The real 640×480 frames (fx = fy = 585), no-return pixels as max_range, camera = world frame.
// With r = 0.46 m and l = 1 m this view has no free space at all (pyramid_builder.h), so the
// real-frame benchmarks use the true radius 0.26 m, as the soundness test does.
constexpr double kRealRadius = 0.26;
const std::vector<BenchScene>& RealFrames() {
  static const std::vector<BenchScene> frames = [] {
    std::vector<BenchScene> out;
    core::Camera cam = testing::RealFrameCamera();
    cam.R_BC = core::Mat3::Identity();
    core::DepthPolicy policy;
    policy.invalid = core::InvalidDepthPolicy::kMaxRange;
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int f = testing::kFirstRealFrame; f < testing::kEndRealFrame; ++f) {
      auto depth = testing::LoadRealDepth(f, policy);
      if (!depth.ok()) continue;
      core::VehicleState state;
      state.v = Vec3(u(rng), u(rng), 1.0 + u(rng));
      core::CandidateSampler sampler(cam, state, core::SamplingRange{1.0, 2.5, 1.0, 4.0, 4.0}, 100 + f);
      BenchScene b{std::move(depth).value(), cam, {}};
      b.candidates.reserve(kCandidates);
      for (int i = 0; i < kCandidates; ++i) b.candidates.push_back(sampler.Build(sampler.Next()));
      out.push_back(std::move(b));
    }
    return out;
  }();
  return frames;
}

// ------------------------------------------------------------------------------------------ builds

void PyramidBuild(benchmark::State& state, const std::vector<BenchScene>& scenes, double r) {
  if (scenes.empty()) {
    state.SkipWithError("no scenes (real frames missing?)");
    return;
  }
  // Queries: the end points of the candidates, as the check's first lookup sees them.
  std::vector<std::unique_ptr<core::PyramidBuilder>> builders;
  std::vector<std::vector<Vec3>> queries;
  for (const BenchScene& s : scenes) {
    core::PyramidParams p;
    p.radius = r;
    builders.push_back(std::make_unique<core::PyramidBuilder>(s.depth, s.camera, p));
    std::vector<Vec3> q;
    for (int i = 0; i < 2000; ++i) {
      const Vec3 end = s.candidates[static_cast<std::size_t>(i)].Position(s.candidates[static_cast<std::size_t>(i)].duration());
      if (builders.back()->MayContain(end)) q.push_back(end);  // the check tries to build only these
    }
    queries.push_back(std::move(q));
  }
  std::size_t scene = 0, index = 0;
  long long built = 0, tried = 0;
  core::Pyramid P;
  for (auto _ : state) {
    while (queries[scene].empty()) scene = (scene + 1) % scenes.size();
    const bool ok = builders[scene]->Build(queries[scene][index], &P);
    benchmark::DoNotOptimize(P);
    built += ok;
    ++tried;
    if (++index == queries[scene].size()) {
      index = 0;
      scene = (scene + 1) % scenes.size();
    }
  }
  state.SetItemsProcessed(tried);
  state.counters["success"] = static_cast<double>(built) / static_cast<double>(std::max(1LL, tried));
}

void BM_PyramidBuild(benchmark::State& state) { PyramidBuild(state, RappidsScenes(), 0.46); }
BENCHMARK(BM_PyramidBuild);

void BM_PyramidBuild_RealFrames(benchmark::State& state) { PyramidBuild(state, RealFrames(), kRealRadius); }
BENCHMARK(BM_PyramidBuild_RealFrames);

// ------------------------------------------------------------------------------------------ checks

void CollisionCheck(benchmark::State& state, const std::vector<BenchScene>& scenes, double r) {
  if (scenes.empty()) {
    state.SkipWithError("no scenes (real frames missing?)");
    return;
  }
  std::size_t scene = 0;
  double net_ns = 0.0, build_ns = 0.0;
  long long free = 0, pyramids = 0, checks = 0, frames = 0;
  for (auto _ : state) {
    const BenchScene& s = scenes[scene];
    scene = (scene + 1) % scenes.size();
    core::PyramidSet set(s.depth, s.camera, Config(r, kBudgetSeconds));
    const auto t0 = std::chrono::steady_clock::now();
    for (const core::Trajectory& traj : s.candidates) free += set.Check(traj).free;
    const double total = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count();
    const double net = total - static_cast<double>(set.total_build_ns());
    state.SetIterationTime(net * 1e-9);
    net_ns += net;
    build_ns += static_cast<double>(set.total_build_ns());
    pyramids += set.size();
    checks += static_cast<long long>(s.candidates.size());
    ++frames;
  }
  state.SetItemsProcessed(checks);
  state.counters["ns_per_check"] = net_ns / static_cast<double>(checks);
  state.counters["free"] = static_cast<double>(free) / static_cast<double>(checks);
  state.counters["pyramids"] = static_cast<double>(pyramids) / static_cast<double>(frames);
  state.counters["build_ms"] = build_ns * 1e-6 / static_cast<double>(frames);
}

void BM_CollisionCheck_RappidsScenes(benchmark::State& state) { CollisionCheck(state, RappidsScenes(), 0.46); }
BENCHMARK(BM_CollisionCheck_RappidsScenes)->UseManualTime()->Unit(benchmark::kMillisecond);

void BM_CollisionCheck_RappidsScenesWindow(benchmark::State& state) { CollisionCheck(state, RappidsWindowScenes(), 0.46); }
BENCHMARK(BM_CollisionCheck_RappidsScenesWindow)->UseManualTime()->Unit(benchmark::kMillisecond);

void BM_CollisionCheck_RealFrames(benchmark::State& state) { CollisionCheck(state, RealFrames(), kRealRadius); }
BENCHMARK(BM_CollisionCheck_RealFrames)->UseManualTime()->Unit(benchmark::kMillisecond);

// ------------------------------------------------------------------------------------------ Embree

// Arg 0: a fresh mesh per frame (what a one-shot `paplan plan` pays); arg 1: rebuilt in place
// through a DepthMeshCache, as a planner running frame after frame does. On one thread (a
// 1-slot arena; the frame planner builds it on one worker), capped at the frame planner's
// reach (depth_max 4 m + r + 1 m) when arg 2 is 1.
void MeshBuild(benchmark::State& state, const std::vector<BenchScene>& scenes) {
  if (scenes.empty()) {
    state.SkipWithError("no scenes (real frames missing?)");
    return;
  }
  const bool cached = state.range(0) != 0;
  kernels::DepthMeshParams params;
  if (state.range(1) != 0) params.max_depth = 4.0 + 0.46 + 1.0;
  tbb::task_arena one(1);
  kernels::DepthMeshCache cache;
  std::size_t scene = 0;
  long long triangles = 0;
  for (auto _ : state) {
    one.execute([&] {
      auto mesh = cached ? cache.Build(scenes[scene].depth, scenes[scene].camera, params)
                         : kernels::DepthMesh::Build(scenes[scene].depth, scenes[scene].camera, params);
      triangles += mesh.value()->mesh_triangles();
      if (cached) cache.Give(std::move(mesh).value());
    });
    scene = (scene + 1) % scenes.size();
  }
  state.SetItemsProcessed(state.iterations());  // frames
  state.counters["triangles"] = static_cast<double>(triangles) / static_cast<double>(state.iterations());
}

void BM_DepthMeshBuild_RappidsScenes(benchmark::State& state) { MeshBuild(state, RappidsScenes()); }
BENCHMARK(BM_DepthMeshBuild_RappidsScenes)->ArgNames({"cached", "capped"})->Args({0, 0})->Args({1, 1})->Unit(benchmark::kMillisecond);

void BM_DepthMeshBuild_RealFrames(benchmark::State& state) { MeshBuild(state, RealFrames()); }
BENCHMARK(BM_DepthMeshBuild_RealFrames)
    ->ArgNames({"cached", "capped"})
    ->Args({0, 0})
    ->Args({1, 0})
    ->Args({1, 1})
    ->Unit(benchmark::kMillisecond);

// Queries at trajectory samples: mode 0 = verdict only (occlusion ray + point query that stops
// at the first triangle within r), mode 1 = full signed clearance (nearest point within r).
void MeshQuery(benchmark::State& state, const std::vector<BenchScene>& scenes, double r) {
  if (scenes.empty()) {
    state.SkipWithError("no scenes (real frames missing?)");
    return;
  }
  const bool full = state.range(0) == 1;
  const std::size_t n_scenes = std::min<std::size_t>(scenes.size(), 4);
  std::vector<std::unique_ptr<kernels::DepthMesh>> meshes;
  std::vector<std::vector<Vec3>> points;
  for (std::size_t s = 0; s < n_scenes; ++s) {
    meshes.push_back(std::move(kernels::DepthMesh::Build(scenes[s].depth, scenes[s].camera, {})).value());
    std::vector<Vec3> p;
    for (int i = 0; i < 500; ++i) {
      const core::Trajectory& traj = scenes[s].candidates[static_cast<std::size_t>(i)];
      for (int k = 0; k <= 20; ++k) {
        const Vec3 x = traj.Position(traj.duration() * k / 20.0);
        if (x.z() >= 1.0) p.push_back(x);
      }
    }
    points.push_back(std::move(p));
  }
  std::size_t s = 0, i = 0;
  double sum = 0.0;
  for (auto _ : state) {
    const Vec3& p = points[s][i];
    sum += full ? meshes[s]->Clearance(p, r) : static_cast<double>(meshes[s]->IsFree(p, r));
    if (++i == points[s].size()) {
      i = 0;
      s = (s + 1) % n_scenes;
    }
  }
  benchmark::DoNotOptimize(sum);
  state.SetItemsProcessed(state.iterations());  // point queries
}

void BM_DepthMeshQuery_RappidsScenes(benchmark::State& state) { MeshQuery(state, RappidsScenes(), 0.46); }
BENCHMARK(BM_DepthMeshQuery_RappidsScenes)->ArgName("full")->Arg(0)->Arg(1);

void BM_DepthMeshQuery_RealFrames(benchmark::State& state) { MeshQuery(state, RealFrames(), kRealRadius); }
BENCHMARK(BM_DepthMeshQuery_RealFrames)->ArgName("full")->Arg(0)->Arg(1);

// --------------------------------------------------------------------------- conservativeness

// The fraction of Embree-free trajectories that the pyramids accept, against a pyramid count
// cap (range 0; 0 = none) and a build-time budget (range 1, µs; 0 = none), as RAPPIDS's
// conservativeness test (Section IV.A) with Embree as the ground truth. Computed once per
// configuration over 100 scenes × 200 candidates (half of them with end points in the part of
// the view where r = 0.46 m leaves free space, so that enough are free).
struct Truth {
  BenchScene scene;
  std::vector<char> embree_free;
};

const std::vector<Truth>& ConservativenessSet() {
  static const std::vector<Truth> set = [] {
    std::vector<Truth> out;
    testing::RappidsSceneGenerator gen(9);
    for (int s = 0; s < 100; ++s) {
      const testing::RappidsScene scene = gen.Next();
      Truth t{{scene.Depth(testing::RappidsPolicy()), scene.camera,
               scene.Candidates(100, 500 + s, testing::RappidsSceneSpec{}.candidates)},
              {}};
      for (const core::Trajectory& w : scene.WindowCandidates(100, 700 + s)) t.scene.candidates.push_back(w);
      auto mesh = kernels::DepthMesh::Build(t.scene.depth, t.scene.camera, {});
      for (const core::Trajectory& traj : t.scene.candidates)
        t.embree_free.push_back(mesh.value()->CheckTrajectory(traj, 0.46, 0.46 / 4, kernels::CheckMode::kVerdict).free);
      out.push_back(std::move(t));
    }
    return out;
  }();
  return set;
}

void BM_Conservativeness(benchmark::State& state) {
  const int cap = static_cast<int>(state.range(0));
  const double budget_us = static_cast<double>(state.range(1));
  long long embree_free = 0, accepted = 0, false_accepts = 0, pyramids = 0;
  for (auto _ : state) {
    for (const Truth& t : ConservativenessSet()) {
      core::CollisionConfig cfg = Config(0.46, budget_us > 0 ? budget_us * 1e-6 : std::numeric_limits<double>::infinity());
      if (cap > 0) cfg.max_pyramids = cap;
      core::PyramidSet set(t.scene.depth, t.scene.camera, cfg);
      for (std::size_t i = 0; i < t.scene.candidates.size(); ++i) {
        const bool p = set.Check(t.scene.candidates[i]).free;
        embree_free += t.embree_free[i];
        accepted += p && t.embree_free[i];
        false_accepts += p && !t.embree_free[i];  // strict: within-tolerance cases would count here
      }
      pyramids += set.size();
    }
  }
  state.counters["conservativeness"] = static_cast<double>(accepted) / static_cast<double>(std::max(1LL, embree_free));
  state.counters["embree_free"] = static_cast<double>(embree_free);
  state.counters["strict_violations"] = static_cast<double>(false_accepts);
  state.counters["pyramids"] = static_cast<double>(pyramids) / 100.0;
}
BENCHMARK(BM_Conservativeness)
    ->ArgNames({"max_pyramids", "budget_us"})
    ->Args({1, 0})
    ->Args({2, 0})
    ->Args({4, 0})
    ->Args({8, 0})
    ->Args({16, 0})
    ->Args({0, 0})
    ->Args({0, 100})
    ->Args({0, 500})
    ->Args({0, 1810})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

}  // namespace
