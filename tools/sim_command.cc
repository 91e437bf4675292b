// `paplan sim`: the closed loop (docs/simulator.md) with the project's own planner (tools/sim_planner.h).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>
#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "commands.h"
#include "paplan/core/json_text.h"
#include "paplan/core/planner_options.h"
#include "paplan/core/yaw_policy.h"
#include "sim/closed_loop.h"
#include "sim/faults.h"
#include "sim/figures.h"
#include "sim/report.h"
#include "sim/sweep.h"
#include "sim/worlds.h"
#include "sim_planner.h"

namespace paplan::tools {

namespace {

// The planners of one call, "original" (agnostic) first: label, k_perc. `label` is --planner's
// (aware or agnostic, or what its FILE.json's k_perc makes it); aware flies the planner's k_perc.
std::vector<std::pair<std::string, double>> Planners(const SimCommandOptions& opt, const std::string& label,
                                                     const core::PlannerConfig& config) {
  if (opt.compare) return {{"agnostic", 0.0}, {"aware", config.k_perc > 0.0 ? config.k_perc : 100.0}};
  if (opt.k_perc >= 0.0) return {{label, opt.k_perc}};
  return {{label, label == "aware" ? config.k_perc : 0.0}};
}

bool IsPlannerName(const std::string& s) { return s == "aware" || s == "agnostic"; }

// The `planner` object of the call: --planner FILE.json's, then --profile, then the options'
// flags; each flag's text read as its option's JSON value.
nlohmann::json PlannerObject(const SimCommandOptions& opt) {
  nlohmann::json j = nlohmann::json::object();
  if (!IsPlannerName(opt.planner)) {
    if (!std::filesystem::is_regular_file(opt.planner))
      throw UsageError("--planner: expected aware, agnostic or a planner FILE.json, got \"" + opt.planner + "\"");
    auto doc = core::ReadJsonFile(opt.planner);
    if (!doc.ok()) throw UsageError("--planner: " + doc.status().message());
    if (!doc->is_object()) throw UsageError("--planner: " + opt.planner + ": expected a planner object");
    j = std::move(doc).value();
  }
  if (!opt.profile.empty()) j["profile"] = opt.profile;
  for (const auto& [name, text] : opt.planner_flags) {
    const core::PlannerOption* o = core::FindPlannerOption(name);
    auto v = core::OptionValueFromText(*o, text);
    if (!v.ok()) throw UsageError(core::SimFlagName(name) + ": " + v.status().message());
    j[name] = *v;
  }
  if (opt.candidates > 0) {
    j["candidates"] = opt.candidates;
    j.erase("budget_ms");
  }
  if (opt.budget_ms > 0.0) {
    j["budget_ms"] = opt.budget_ms;
    j.erase("candidates");
  }
  if (opt.threads >= 0) j["threads"] = opt.threads;
  return j;
}

// The simulator's planner for the call; an error names the flag that set the field, or the file.
SimPlannerOptions ResolvePlanner(const SimCommandOptions& opt, const nlohmann::json& planner) {
  const std::string path = "planner";
  auto popt = ResolveSimPlanner(planner, path);
  if (popt.ok()) return std::move(popt).value();
  const std::string m = popt.status().message();  // "planner.<option>[...]: ..."
  const std::string prefix = path + ".";
  const std::string option =
      m.compare(0, prefix.size(), prefix) == 0 ? m.substr(prefix.size(), m.find_first_of(".[:", prefix.size()) - prefix.size())
                                               : "";
  const std::string rest = m.substr(std::min(m.size(), prefix.size() + option.size()));
  if (option == "profile" && !opt.profile.empty()) throw UsageError("--profile" + rest);
  if (opt.planner_flags.count(option) || option == "candidates" || option == "budget_ms" || option == "threads")
    throw UsageError(core::SimFlagName(option) + rest);
  if (!IsPlannerName(opt.planner)) throw UsageError("--planner: " + opt.planner + ": " + m);
  throw UsageError(m);
}

// The options of every planner's runs, validated before anything runs or is written.
// exposure_ms < 0: the world's light level.
std::vector<sim::SimOptions> RunOptions(const sim::World& world, const SimCommandOptions& opt, double exposure_ms,
                                        const std::string& planner_label, const core::PlannerConfig& config) {
  std::vector<sim::SimOptions> out;
  for (const auto& [label, k_perc] : Planners(opt, planner_label, config)) {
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
    auto faults = sim::ParseFaults(opt.faults);
    if (!faults.ok()) throw UsageError("--faults: " + faults.status().message());
    so.faults = std::move(faults).value();
    FollowPlanner(config, &so);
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
                 popt.config.tilt_max_deg, so.runs, static_cast<unsigned long long>(so.seed));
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
  if (opt.runs < 1) throw UsageError("--runs: must be >= 1, got " + std::to_string(opt.runs));
  if (opt.k_perc >= 0.0 && opt.compare) throw UsageError("--k-perc: not with --compare (it sets --planner's k_perc)");
  if (std::isnan(opt.k_perc)) throw UsageError("--k-perc: must be a finite number >= 0");
  if (opt.out.empty() && !opt.print_config) throw UsageError("--out: an output directory is required");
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
  if (auto faults = sim::ParseFaults(opt.faults); !faults.ok())
    throw UsageError("--faults: " + faults.status().message());
  // The planner: one `planner` object, read as every entry point reads it (sim_planner.h).
  const nlohmann::json planner = PlannerObject(opt);
  SimPlannerOptions popt = ResolvePlanner(opt, planner);
  if (opt.print_config) {
    // What the options resolved to (the same reader as FRAME.json's), and what the flights use.
    nlohmann::json flown = core::PlannerConfigJson(popt.config);
    flown.erase("seed");
    PrintJson({{"planner", core::PlannerConfigJson(ValueOrThrow(core::ParsePlannerConfig(planner, "planner")))},
               {"flown", flown},
               {"seed", "each run's planner seed is derived from --seed (sim/closed_loop.h)"}});
    return 0;
  }
  const std::string label =
      IsPlannerName(opt.planner) ? opt.planner : (popt.config.k_perc > 0.0 ? "aware" : "agnostic");
  auto world = sim::MakeWorld(opt.world, opt.world_seed);
  if (!world.ok()) throw UsageError("--world: " + world.status().message());
  popt.backend = backend;
  popt.verbose = opt.verbose;

  // The figures are drawn by matplotlib after the flights (sim/figures.h); without it, one
  // warning and no figures.
  sim::Plotter plotter;
  auto warn_once = [&plotter]() {
    if (!plotter.warning().empty()) std::fprintf(stderr, "sim: warning: %s\n", plotter.warning().c_str());
  };

  if (!opt.exposure_sweep_given) {
    const std::vector<sim::SimOptions> runs = RunOptions(*world, opt, opt.exposure_ms, label, popt.config);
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
  for (double ms : sweep_ms) per_exposure.push_back(RunOptions(*world, opt, ms, label, popt.config));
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
