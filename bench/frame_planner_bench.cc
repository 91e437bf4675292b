// End-to-end planning frames (issue: scheduler), 640×480 depth, 150 features, 2 threads, a
// 60 ms budget, FrameCollisionStage + PlanFrame:
//   - OpenScene: an analytic open scene (a ground plane 1.5 m below and a wall 25 m ahead),
//     the SPEC §10 camera (f = 386);
//   - RealFrames: the real RGB-D frames of test/data/rgbd-frames (f = 585), features on their surfaces,
//     radius_plan = 0.26 m (with 0.46 m this camera's view has no free space at l = 1 m:
//     pyramid_builder.h), no-return pixels as max_range;
//   - KitchenStream: the same 50 frames as a flight, with their recorded poses, stepped through
//     the receding horizon (PlannerSession::Step) in order, as `paplan run` streams them
//     (bench/compare_run_bench.py sets the two side by side).
// The frame's clock starts before the collision stage is created, so the frame time and the
// overrun include everything: the stage's set-up, the search, the Embree mesh that one worker
// builds during the search, and the safety net. The search's margin is measured frame by frame
// as RecedingHorizonPlanner measures it (MeasuredMargin). Each benchmark prints one JSON line
// with the per-frame counters, p50/p99 frame time and overrun, and per-stage CPU ms.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <random>
#include <vector>

#include "paplan/core/flatness.h"
#include "paplan/core/frame.h"
#include "paplan/scheduler/planner_session.h"
#include "testing/rappids_scenes.h"
#include "testing/real_frames.h"

namespace {

using paplan::core::Vec3;
namespace core = paplan::core;
namespace scheduler = paplan::scheduler;

// The benchmarks plan with the paper profile (SPEC §10, core/planner_options.h): their figures
// compare with RAPPIDS's configuration, and stay comparable from version to version.
struct FrameScene {
  explicit FrameScene(core::DepthImage d) : depth(std::move(d)) { input.config = core::PlannerConfig(core::Profile::kPaper); }
  core::DepthImage depth;
  scheduler::FrameInput input;  // camera, state, goal, features, config (seed set per frame)
};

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

const std::vector<FrameScene>& OpenScenes() {
  static const std::vector<FrameScene> scenes = [] {
    std::vector<FrameScene> out;
    const core::Camera cam;  // 640×480, f = 386
    const core::DepthImage depth = OpenSceneDepth(cam);
    for (std::uint64_t s = 1; s <= 8; ++s) {
      FrameScene f(depth);
      scheduler::FrameInput& in = f.input;
      in.camera = cam;
      in.state.p = Vec3(0.0, 0.0, 1.5);
      in.state.v = Vec3(1.0, 0.0, 0.0);
      in.state.R_WB = core::AttitudeFromAcceleration(in.state.a, 0.0);
      in.goal = Vec3(30.0, 0.0, 1.5);
      std::mt19937_64 rng(s);
      std::uniform_real_distribution<double> u(0.0, 1.0);
      for (int i = 0; i < 150; ++i)
        in.features.emplace_back(i % 2 ? 25.0 : 3.0 + 20.0 * u(rng), -8.0 + 16.0 * u(rng), i % 2 ? 4.0 * u(rng) : 0.0);
      out.push_back(std::move(f));
    }
    return out;
  }();
  return scenes;
}

// The real frames, the camera at the world origin looking along +x (forward mount), hovering;
// 150 features at random valid pixels of each frame, the goal 10 m ahead.
const std::vector<FrameScene>& RealScenes() {
  static const std::vector<FrameScene> scenes = [] {
    std::vector<FrameScene> out;
    const core::Camera cam = paplan::testing::RealFrameCamera();
    core::DepthPolicy policy;
    policy.invalid = core::InvalidDepthPolicy::kMaxRange;
    for (int k = paplan::testing::kFirstRealFrame; k < paplan::testing::kEndRealFrame; k += 5) {
      auto depth = paplan::testing::LoadRealDepth(k, policy);
      if (!depth.ok()) continue;
      FrameScene f(std::move(depth).value());
      scheduler::FrameInput& in = f.input;
      in.camera = cam;
      in.state.p = Vec3(0.0, 0.0, 1.5);
      in.state.R_WB = core::AttitudeFromAcceleration(in.state.a, 0.0);
      in.goal = Vec3(10.0, 0.0, 1.5);
      in.config.radius_plan = 0.26;
      in.config.depth = policy;
      std::mt19937_64 rng(static_cast<std::uint64_t>(k));
      std::uniform_int_distribution<int> pu(0, cam.width - 1), pv(0, cam.height - 1);
      for (int tries = 0; in.features.size() < 150 && tries < 100000; ++tries) {
        const int u = pu(rng), v = pv(rng);
        const float d = f.depth.at(u, v);
        if (!(d > 0.3f && d < 10.0f)) continue;
        in.features.push_back(in.state.p + in.state.R_WB * (cam.t_BC + cam.R_BC * cam.Deproject(u, v, d)));
      }
      out.push_back(std::move(f));
    }
    return out;
  }();
  return scenes;
}

// RAPPIDS's scenes (test/testing/rappids_scenes.h) at 640×480 with f = 386.643, the resolution
// of RAPPIDS's own `Benchmarker --test_type 2 --w 640 --h 480 --f 386.643 --cx 320 --cy 240`
// (bench/compare_rappids_frame.py runs the two side by side): two 0.2 m bars at 1.5–3 m and no
// return beyond. The scene's camera frame becomes the default forward mount of a vehicle at
// (0, 0, 1.5) with its drawn velocity and acceleration (camera frame → world through R_BC), the
// attitude that acceleration needs, the goal 30 m ahead (RAPPIDS explores along the optical
// axis); 150 features at random pixels, on a bar at its depth or, where there is no return,
// 5–15 m away.
const std::vector<FrameScene>& RappidsFrameScenes() {
  static const std::vector<FrameScene> scenes = [] {
    std::vector<FrameScene> out;
    paplan::testing::RappidsSceneSpec spec;
    spec.width = 640;
    spec.height = 480;
    spec.f = 386.643;
    spec.cx = 320.0;
    spec.cy = 240.0;
    paplan::testing::RappidsSceneGenerator gen(1, spec);
    for (int k = 0; k < 8; ++k) {
      const paplan::testing::RappidsScene scene = gen.Next();
      FrameScene f(scene.Depth(paplan::testing::RappidsPolicy()));
      scheduler::FrameInput& in = f.input;
      in.camera = core::Camera();
      in.camera.fx = in.camera.fy = spec.f;
      in.camera.cx = spec.cx;
      in.camera.cy = spec.cy;
      in.config.depth = paplan::testing::RappidsPolicy();
      in.state.p = Vec3(0.0, 0.0, 1.5);
      in.state.v = in.camera.R_BC * scene.state.v;
      in.state.a = in.camera.R_BC * scene.state.a;
      in.state.R_WB = core::AttitudeFromAcceleration(in.state.a, 0.0);
      in.goal = in.state.p + Vec3(30.0, 0.0, 0.0);
      std::mt19937_64 rng(100 + static_cast<std::uint64_t>(k));
      std::uniform_int_distribution<int> pu(0, spec.width - 1), pv(0, spec.height - 1);
      std::uniform_real_distribution<double> far(5.0, 15.0);
      const core::Mat3 R_WC = in.state.R_WB * in.camera.R_BC;
      const Vec3 t_WC = in.state.p + in.state.R_WB * in.camera.t_BC;
      while (in.features.size() < 150) {
        const int u = pu(rng), v = pv(rng);
        const float d = f.depth.at(u, v);
        const double depth = d > 0.0f && d < 10.0f ? static_cast<double>(d) : far(rng);
        in.features.push_back(t_WC + R_WC * in.camera.Deproject(u, v, depth));
      }
      out.push_back(std::move(f));
    }
    return out;
  }();
  return scenes;
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

void RunFrames(benchmark::State& state, const char* name, const std::vector<FrameScene>& scenes, bool prune,
               bool safety_net = true) {
  if (scenes.empty()) {
    state.SkipWithError("no frames (is test/data/rgbd-frames present?)");
    return;
  }
  constexpr double kBudgetMs = 60.0;
  constexpr int kThreads = 2;
  std::vector<double> frame_ms, setup_ms, verifier_ms, overrun_ms;
  scheduler::Counters sum;  // over the timed frames
  long long frames = 0;
  std::uint64_t seed = 1;
  // One session, as a planner running frame after frame keeps it: the mesh is rebuilt in place
  // and the margin measured. The first frame allocates the mesh (its frame time is reported as
  // cold_frame_ms and not counted below): a vehicle pays that once, before take-off.
  core::PlannerConfig config = scenes.front().input.config;
  config.prune = prune;
  config.safety_net = safety_net;
  config.budget_ms = kBudgetMs;
  config.threads = kThreads;
  scheduler::PlannerSession session(config, paplan::kernels::FastestBackend());
  double cold_frame_ms = 0.0;
  {
    const auto r = session.Plan(scenes.front().input, scenes.front().depth);
    if (r.ok()) cold_frame_ms = r->counters.stage_ms.total_ms;
  }
  for (auto _ : state) {
    const FrameScene& scene = scenes[static_cast<std::size_t>(frames) % scenes.size()];
    config.seed = seed++;
    session.Reconfigure(config);
    const auto r = session.Plan(scene.input, scene.depth);
    if (!r.ok()) {
      state.SkipWithError(r.status().message().c_str());
      return;
    }
    benchmark::DoNotOptimize(r);
    const scheduler::Counters& c = r->counters;
    frame_ms.push_back(c.stage_ms.total_ms);
    overrun_ms.push_back(c.overrun_ms);
    setup_ms.push_back(c.stage_ms.setup_ms);
    verifier_ms.push_back(c.stage_ms.verifier_build_ms);
    scheduler::AddCounts(&sum, c);
    ++frames;
  }
  const double n = static_cast<double>(frames);
  const scheduler::StageTimes& cpu = sum.stage_ms;
  state.SetItemsProcessed(sum.evaluated());
  state.counters["evaluated_per_frame"] = static_cast<double>(sum.evaluated()) / n;
  state.counters["generated_per_frame"] = static_cast<double>(sum.generated()) / n;
  state.counters["overrun_ms_p99"] = Percentile(overrun_ms, 0.99);
  std::printf(
      "{\"bench\": \"frame\", \"scene\": \"%s\", \"depth\": \"640x480\", \"features\": 150, \"threads\": %d, "
      "\"budget_ms\": %.1f, \"prune\": %s, \"safety_net\": %s, \"frames\": %lld, \"generated_per_frame\": %.0f, "
      "\"evaluated_per_frame\": %.0f, \"pruned_per_frame\": %.0f, \"perception_cut_per_frame\": %.0f, \"infeasible_per_frame\": %.0f, "
      "\"colliding_per_frame\": %.0f, \"frame_ms_p50\": %.2f, \"frame_ms_p99\": %.2f, \"overrun_ms_p50\": %.3f, "
      "\"overrun_ms_p99\": %.3f, \"setup_ms_p50\": %.2f, \"verifier_build_ms_p50\": %.1f, \"cold_frame_ms\": %.1f, "
      "\"stage_cpu_ms\": {\"generate\": %.2f, \"prune\": %.2f, \"feasibility\": %.2f, \"collision\": %.2f, "
      "\"perception\": %.2f, \"select\": %.2f, \"verify\": %.2f}}\n",
      name, kThreads, kBudgetMs, prune ? "true" : "false", safety_net ? "true" : "false", frames,
      static_cast<double>(sum.generated()) / n, static_cast<double>(sum.evaluated()) / n, static_cast<double>(sum.pruned()) / n,
      static_cast<double>(sum.perception_cut()) / n, static_cast<double>(sum.infeasible()) / n, static_cast<double>(sum.colliding()) / n, Percentile(frame_ms, 0.5), Percentile(frame_ms, 0.99),
      Percentile(overrun_ms, 0.5), Percentile(overrun_ms, 0.99), Percentile(setup_ms, 0.5),
      Percentile(verifier_ms, 0.5), cold_frame_ms, cpu.generate_ms / n, cpu.prune_ms / n, cpu.feasibility_ms / n,
      cpu.collision_ms / n, cpu.perception_ms / n, cpu.select_ms / n, cpu.verify_ms / n);
  std::fflush(stdout);
}

// The kitchen sequence as `paplan run` reads its stream: R_WB projected onto the nearest
// rotation and the yaw taken from it (core/frame.cc ReadAttitude, ReadState), the settings of
// RealScenes in budget mode. Each pass is one flight of the 50 frames on a session of its own,
// as one `paplan run` process streams them: its margin is learnt from its own frames, and its
// first frame allocates the mesh storage and is left out (compare_run_bench leaves `paplan
// run`'s first line out too).
void BM_Frame_KitchenStream(benchmark::State& state) {
  const paplan::testing::KitchenSequence seq = paplan::testing::LoadKitchenSequence();
  if (seq.frames.empty()) {
    state.SkipWithError("no kitchen sequence (is test/data/rgbd-frames present?)");
    return;
  }
  core::DepthPolicy policy;
  policy.invalid = core::InvalidDepthPolicy::kMaxRange;
  std::vector<core::DepthImage> depth;
  std::vector<scheduler::FrameData> data;
  for (const paplan::testing::KitchenFrame& k : seq.frames) {
    auto d = paplan::testing::LoadRealDepth(k.index, policy);
    if (!d.ok()) {
      state.SkipWithError(d.status().message().c_str());
      return;
    }
    depth.push_back(std::move(d).value());
    scheduler::FrameData f;
    f.camera = paplan::testing::RealFrameCamera();
    f.state.p = k.p;
    f.state.v = k.v;
    f.state.R_WB = core::NearestRotation(k.R_WB);
    f.yaw = core::YawOfAttitude(f.state.R_WB);
    f.goal = seq.goal;
    f.features = k.features;
    data.push_back(std::move(f));
  }
  core::PlannerConfig config(core::Profile::kPaper);
  config.radius_plan = 0.26;
  config.depth = policy;
  config.prune = false;
  config.budget_ms = 60.0;
  config.threads = 2;
  std::optional<scheduler::PlannerSession> session;
  const std::size_t n = data.size();
  std::size_t i = 0;
  long long frames = 0, evaluated = 0;
  std::vector<double> overrun_ms;
  double search_ms = 0.0;
  for (auto _ : state) {
    if (i % n == 0) session.emplace(config, paplan::kernels::FastestBackend());
    const auto r = session->Step(data[i % n], depth[i % n], seq.frames[i % n].t);
    if (!r.ok()) {
      state.SkipWithError(r.status().message().c_str());
      return;
    }
    benchmark::DoNotOptimize(r);
    if (i % n != 0) {
      const scheduler::Counters& c = r->frame.counters;
      const scheduler::StageTimes& st = c.stage_ms;
      evaluated += c.evaluated();
      search_ms += st.generate_ms + st.prune_ms + st.feasibility_ms + st.collision_ms + st.perception_ms + st.select_ms;
      overrun_ms.push_back(c.overrun_ms);
      ++frames;
    }
    ++i;
  }
  const double per_frame = frames > 0 ? static_cast<double>(evaluated) / static_cast<double>(frames) : 0.0;
  state.counters["evaluated_per_frame"] = per_frame;
  state.counters["overrun_ms_p99"] = Percentile(overrun_ms, 0.99);
  std::printf("{\"bench\": \"kitchen_stream\", \"frames\": %lld, \"evaluated_per_frame\": %.1f, "
              "\"evaluated_per_search_s\": %.0f, \"overrun_ms_p99\": %.3f}\n",
              frames, per_frame, search_ms > 0 ? 1e3 * static_cast<double>(evaluated) / search_ms : 0.0,
              Percentile(overrun_ms, 0.99));
  std::fflush(stdout);
}

void BM_Frame_OpenScene_NoPrune(benchmark::State& state) { RunFrames(state, "open", OpenScenes(), false); }
void BM_Frame_OpenScene_Prune(benchmark::State& state) { RunFrames(state, "open", OpenScenes(), true); }
void BM_Frame_OpenScene_NoPrune_NoSafetyNet(benchmark::State& state) {
  RunFrames(state, "open", OpenScenes(), false, false);
}
void BM_Frame_RappidsScenes_Prune(benchmark::State& state) { RunFrames(state, "rappids", RappidsFrameScenes(), true); }
void BM_Frame_RappidsScenes_NoPrune(benchmark::State& state) { RunFrames(state, "rappids", RappidsFrameScenes(), false); }
void BM_Frame_RealFrames_NoPrune(benchmark::State& state) { RunFrames(state, "real", RealScenes(), false); }
void BM_Frame_RealFrames_Prune(benchmark::State& state) { RunFrames(state, "real", RealScenes(), true); }
void BM_Frame_RealFrames_NoPrune_NoSafetyNet(benchmark::State& state) {
  RunFrames(state, "real", RealScenes(), false, false);
}
BENCHMARK(BM_Frame_OpenScene_NoPrune)->Unit(benchmark::kMillisecond)->Iterations(40)->UseRealTime();
BENCHMARK(BM_Frame_OpenScene_Prune)->Unit(benchmark::kMillisecond)->Iterations(40)->UseRealTime();
BENCHMARK(BM_Frame_OpenScene_NoPrune_NoSafetyNet)->Unit(benchmark::kMillisecond)->Iterations(40)->UseRealTime();
BENCHMARK(BM_Frame_RappidsScenes_Prune)->Unit(benchmark::kMillisecond)->Iterations(40)->UseRealTime();
BENCHMARK(BM_Frame_RappidsScenes_NoPrune)->Unit(benchmark::kMillisecond)->Iterations(40)->UseRealTime();
BENCHMARK(BM_Frame_RealFrames_NoPrune)->Unit(benchmark::kMillisecond)->Iterations(40)->UseRealTime();
BENCHMARK(BM_Frame_RealFrames_Prune)->Unit(benchmark::kMillisecond)->Iterations(40)->UseRealTime();
BENCHMARK(BM_Frame_RealFrames_NoPrune_NoSafetyNet)->Unit(benchmark::kMillisecond)->Iterations(40)->UseRealTime();
// Two flights of the 50 frames.
BENCHMARK(BM_Frame_KitchenStream)->Unit(benchmark::kMillisecond)->Iterations(100)->UseRealTime();

}  // namespace
