// `paplan sim`: the closed loop (docs/simulator.md) with the project's own planner (tools/sim_planner.h).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>
#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "commands.h"
#include "paplan/core/yaw_policy.h"
#include "sim/closed_loop.h"
#include "sim/figures.h"
#include "sim/report.h"
#include "sim/sweep.h"
#include "sim/worlds.h"
#include "sim_planner.h"

namespace paplan::tools {

namespace {

// The minimum height the simulator's planner flies at (planner z_floor), m: the ground is at 0.
constexpr double kSimMinHeightM = 0.6;

// The planners of one call, "original" (agnostic) first: label, k_perc.
std::vector<std::pair<std::string, double>> Planners(const SimCommandOptions& opt) {
  if (opt.compare) return {{"agnostic", 0.0}, {"aware", 100.0}};
  if (opt.k_perc >= 0.0) return {{opt.planner, opt.k_perc}};
  return {{opt.planner, opt.planner == "aware" ? 100.0 : 0.0}};
}

// The options of every planner's runs, validated before anything runs or is written.
// exposure_ms < 0: the world's light level.
std::vector<sim::SimOptions> RunOptions(const sim::World& world, const SimCommandOptions& opt, double exposure_ms,
                                        core::YawMode yaw_mode) {
  std::vector<sim::SimOptions> out;
  for (const auto& [label, k_perc] : Planners(opt)) {
    sim::SimOptions so = sim::DefaultSimOptions(world);
    so.planner = label;
    so.k_perc = k_perc;
    so.runs = opt.runs;
    so.seed = opt.seed;
    so.world_seed = opt.world_seed;
    if (exposure_ms >= 0.0) so.features.camera.exposure_s = exposure_ms * 1e-3;
    if (opt.max_duration_s > 0.0) so.max_duration_s = opt.max_duration_s;
    // Fidelity options (RunSim has checked the names).
    auto depth = sim::DepthSensorModel(opt.depth_sensor);
    if (!depth.ok()) throw UsageError("--depth-sensor: " + depth.status().message());
    depth->rate_hz = so.depth.rate_hz;
    depth->camera = so.depth.camera;
    so.depth = std::move(depth).value();
    so.latency_frames = opt.latency_frames;
    so.vehicle.rigid_body = opt.vehicle == "rigid";
    so.vio_known_map = opt.vio_map == "true";
    so.yaw_mode = yaw_mode;
    ThrowIfError(so.Validate());
    out.push_back(std::move(so));
  }
  return out;
}

std::vector<sim::SimResult> RunPlanners(const sim::World& world, const std::vector<sim::SimOptions>& runs,
                                        const SimPlannerOptions& popt, const std::string& prefix) {
  std::vector<sim::SimResult> results;
  for (const sim::SimOptions& so : runs) {
    std::fprintf(stderr,
                 "sim: %s%s, planner %s (k_perc %g), exposure %.3g ms, yaw %s%s, v_max %g m/s, sampling %s, altitude band %g m, "
                 "rest clearance %g m, rescue %d, tilt limit %g deg, %d run(s), seed %llu\n",
                 prefix.c_str(), so.world.c_str(), so.planner.c_str(), so.k_perc, so.features.camera.exposure_s * 1e3,
                 core::ToString(so.yaw_mode),
                 so.yaw_mode == core::YawMode::kAware ? (" (spread " + std::to_string(popt.config.yaw_spread).substr(0, 5) + " rad)").c_str() : "",
                 popt.config.v_max, core::ToString(popt.config.sampling.attitude),
                 popt.config.sampling.altitude_band, popt.config.rest_clearance, popt.config.rescue_candidates,
                 popt.config.tilt_max * 180.0 / core::kPi, so.runs, static_cast<unsigned long long>(so.seed));
    auto r = sim::RunSimulation(world, so, MakeSimPlanner(popt), [&](const std::string& line) {
      std::fprintf(stderr, "sim: %s[%s] %s\n", prefix.c_str(), so.planner.c_str(), line.c_str());
    });
    if (!r.ok()) throw std::runtime_error(r.status().message());
    results.push_back(std::move(r).value());
  }
  return results;
}

// --out must be a folder this process can create and write, and not an existing file: checked
// (and the folder created) before anything flies, so that a bad path fails at once.
void CheckOutputFolder(const std::string& out) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path dir(out);
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw UsageError("--out: " + out + " exists and is not a folder");
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) throw UsageError("--out: cannot create the folder " + out + (ec ? " (" + ec.message() + ")" : ""));
  const fs::path probe = dir / ".paplan_write_test";
  std::FILE* f = std::fopen(probe.string().c_str(), "wb");
  if (f == nullptr) throw UsageError("--out: cannot write into the folder " + out);
  std::fclose(f);
  fs::remove(probe, ec);
}

}  // namespace

std::string SimWorldHelp() {
  std::string scenes, tests;
  for (const sim::WorldInfo& w : sim::WorldCatalogue()) {
    std::string& list = w.for_tests ? tests : scenes;
    list += (list.empty() ? "" : "|") + w.name;
  }
  return scenes + " (or a test world: " + tests + ")";
}

int RunSim(const SimCommandOptions& opt) {
  std::vector<double> sweep_ms;
  if (opt.exposure_sweep_given) {
    if (opt.exposure_ms >= 0.0) throw UsageError("--exposure-sweep: cannot be combined with --exposure-ms");
    auto list = sim::ParseExposureList(opt.exposure_sweep);
    if (!list.ok()) throw UsageError("--exposure-sweep: " + list.status().message());
    sweep_ms = std::move(list).value();
  }
  const kernels::Backend backend = ResolveBackend(opt.backend);
  if (opt.planner != "aware" && opt.planner != "agnostic")
    throw UsageError("--planner: expected aware or agnostic, got \"" + opt.planner + "\"");
  if (opt.runs < 1) throw UsageError("--runs: must be >= 1, got " + std::to_string(opt.runs));
  if (opt.k_perc >= 0.0 && opt.compare) throw UsageError("--k-perc: not with --compare (it sets --planner's k_perc)");
  if (std::isnan(opt.k_perc)) throw UsageError("--k-perc: must be a finite number >= 0");
  if (opt.out.empty()) throw UsageError("--out: an output directory is required");
  if (opt.candidates < 1) throw UsageError("--candidates: must be >= 1");
  // paplan_main.cc checks the numbers' ranges; here what the options mean together, and the
  // output folder, before the first flight.
  if (!(std::isfinite(opt.max_duration_s) && opt.max_duration_s >= 0.0))
    throw UsageError("--max-duration-s: must be a finite number > 0");
  if (std::isnan(opt.exposure_ms)) throw UsageError("--exposure-ms: must be a finite number >= 0");
  if (auto depth = sim::DepthSensorModel(opt.depth_sensor); !depth.ok())
    throw UsageError("--depth-sensor: " + depth.status().message());
  if (opt.latency_frames < 0 || opt.latency_frames > 15)
    throw UsageError("--latency-frames: must be in [0, 15], got " + std::to_string(opt.latency_frames));
  if (opt.vehicle != "perfect" && opt.vehicle != "rigid")
    throw UsageError("--vehicle: expected perfect or rigid, got \"" + opt.vehicle + "\"");
  if (opt.vio_map != "estimated" && opt.vio_map != "true")
    throw UsageError("--vio-map: expected estimated or true, got \"" + opt.vio_map + "\"");
  core::YawMode yaw_mode = core::YawMode::kFaceGoal;
  if (!core::ParseYawMode(opt.yaw_mode, &yaw_mode))
    throw UsageError("--yaw-mode: expected goal, velocity or aware, got \"" + opt.yaw_mode + "\"");
  if (!(std::isfinite(opt.v_max) && opt.v_max >= 0.0)) throw UsageError("--v-max: must be a finite number > 0");
  if (!(std::isfinite(opt.tilt_max_deg) && opt.tilt_max_deg > 0.0 && opt.tilt_max_deg <= 90.0))
    throw UsageError("--tilt-max-deg: must be a number in (0, 90]");
  if (std::isnan(opt.yaw_spread) || opt.yaw_spread > core::kPi)
    throw UsageError("--yaw-spread: must be a number in [0, pi]");
  if (opt.yaw_spread >= 0.0 && yaw_mode != core::YawMode::kAware)
    throw UsageError("--yaw-spread: only with --yaw-mode aware");
  core::SamplingAttitude attitude = core::SamplingAttitude::kLevel;
  if (!core::ParseSamplingAttitude(opt.sampling_attitude, &attitude))
    throw UsageError("--sampling-attitude: expected level or body, got \"" + opt.sampling_attitude + "\"");
  if (!(std::isfinite(opt.altitude_band) && opt.altitude_band >= 0.0))
    throw UsageError("--altitude-band: must be a finite number >= 0");
  if (!(std::isfinite(opt.rest_clearance) && opt.rest_clearance >= 0.0))
    throw UsageError("--rest-clearance: must be a finite number >= 0");
  if (opt.rescue_candidates < 0 || opt.rescue_candidates > 1024)
    throw UsageError("--rescue-candidates: must be in [0, 1024], got " + std::to_string(opt.rescue_candidates));
  auto world = sim::MakeWorld(opt.world, opt.world_seed);
  if (!world.ok()) throw UsageError("--world: " + world.status().message());

  SimPlannerOptions popt;
  popt.backend = backend;
  popt.config.candidates = opt.candidates;
  popt.config.threads = opt.threads;
  // Every world's ground is at z = 0: the planner keeps its trajectories above the SPEC §4
  // minimum height, so that end points sampled from a camera pitched down by acceleration do
  // not take the vehicle down to where its planning sphere meets the ground (docs/simulator.md).
  popt.config.has_floor = true;
  popt.config.z_floor = kSimMinHeightM;
  popt.budget_ms = opt.budget_ms;
  popt.verbose = opt.verbose;
  if (opt.v_max > 0.0) popt.config.v_max = opt.v_max;
  // The tilt limit (docs/scheduler.md, "The tilt limit"): SPEC §4's thrust limits let the
  // vehicle tilt 70°, and a forward camera pitched that far loses the features the VIO tracks.
  popt.config.tilt_max = opt.tilt_max_deg * core::kPi / 180.0;
  // Sampling that does not dive (docs/scheduler.md, "Sampling that does not dive"): the aware planner's perception
  // cost favours the floor's features, and a camera pitched by acceleration pulls end points
  // down; both take the vehicle to its minimum height, where the vertical window closes.
  popt.config.sampling.attitude = attitude;
  popt.config.sampling.altitude_band = opt.altitude_band;
  // Room to rest (docs/scheduler.md): stopping against a trunk leaves nothing to clear.
  popt.config.rest_clearance = opt.rest_clearance;
  if (opt.yaw_spread >= 0.0) popt.config.yaw_spread = opt.yaw_spread;
  // The Embree second opinion for the pyramids' conservative rejections (64 by default): in the
  // forest it raises the aware planner's mean speed from 2.2 to 2.6 m/s under the tilt limit
  // (docs/simulator.md, "The flight settings").
  popt.config.rescue_candidates = opt.rescue_candidates;

  // The figures are drawn by matplotlib after the flights (sim/figures.h); without it, one
  // warning and no figures.
  sim::Plotter plotter;
  auto warn_once = [&plotter]() {
    if (!plotter.warning().empty()) std::fprintf(stderr, "sim: warning: %s\n", plotter.warning().c_str());
  };

  if (!opt.exposure_sweep_given) {
    const std::vector<sim::SimOptions> runs = RunOptions(*world, opt, opt.exposure_ms, yaw_mode);
    CheckOutputFolder(opt.out);
    const std::vector<sim::SimResult> results = RunPlanners(*world, runs, popt, "");
    const core::Status written = sim::WriteSimOutputs(opt.out, *world, results, &plotter);
    if (!written.ok()) throw UsageError("--out: " + written.message());
    std::fprintf(stderr, "sim: wrote %s/metrics.json, frames.csv, world.json, report.md%s\n", opt.out.c_str(),
                 plotter.warning().empty() ? " and the figures" : "");
    warn_once();
    PrintJson(sim::MetricsDocument(results)["summary"]);
    return 0;
  }

  // The sweep: every exposure's options are checked before the first flight.
  std::vector<std::vector<sim::SimOptions>> per_exposure;
  for (double ms : sweep_ms) per_exposure.push_back(RunOptions(*world, opt, ms, yaw_mode));
  CheckOutputFolder(opt.out);
  sim::Sweep sweep;
  sweep.world = opt.world;
  sweep.seed = opt.seed;
  sweep.world_seed = opt.world_seed;
  sweep.runs = opt.runs;
  for (std::size_t i = 0; i < sweep_ms.size(); ++i) {
    char prefix[64];
    std::snprintf(prefix, sizeof prefix, "exposure %zu/%zu (%g ms): ", i + 1, sweep_ms.size(), sweep_ms[i]);
    const std::vector<sim::SimResult> results = RunPlanners(*world, per_exposure[i], popt, prefix);
    sweep.points.push_back(sim::MakeSweepPoint(sweep_ms[i], results));
    const std::string dir = (std::filesystem::path(opt.out) / sweep.points.back().dir).string();
    const core::Status written = sim::WriteSimOutputs(dir, *world, results, &plotter);
    if (!written.ok()) throw UsageError("--out: " + written.message());
    std::fprintf(stderr, "sim: %swrote %s\n", prefix, dir.c_str());
  }
  const core::Status written = sim::WriteSweepOutputs(opt.out, sweep, &plotter);
  if (!written.ok()) throw UsageError("--out: " + written.message());
  std::fprintf(stderr, "sim: wrote %s/sweep.json, sweep.md%s\n", opt.out.c_str(),
               plotter.warning().empty() ? " and sweep.png" : "");
  warn_once();
  PrintJson(sim::SweepDocument(sweep));
  return 0;
}

}  // namespace paplan::tools
