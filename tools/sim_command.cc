// `paplan sim`: the closed loop of issue 5 with the project's own planner (tools/sim_planner.h).
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "commands.h"
#include "sim/closed_loop.h"
#include "sim/report.h"
#include "sim/worlds.h"
#include "sim_planner.h"

namespace paplan::tools {

int RunSim(const SimCommandOptions& opt) {
  const kernels::Backend backend = ResolveBackend(opt.backend);
  if (opt.planner != "aware" && opt.planner != "agnostic")
    throw UsageError("--planner: expected aware or agnostic, got \"" + opt.planner + "\"");
  if (opt.runs < 1) throw UsageError("--runs: must be >= 1, got " + std::to_string(opt.runs));
  if (opt.out.empty()) throw UsageError("--out: an output directory is required");
  if (opt.candidates < 1) throw UsageError("--candidates: must be >= 1");
  auto world = sim::MakeWorld(opt.world, opt.world_seed);
  if (!world.ok()) throw UsageError("--world: " + world.status().message());

  std::vector<std::pair<std::string, double>> planners;  // label, k_perc; "original" first
  if (opt.compare) {
    planners = {{"agnostic", 0.0}, {"aware", 100.0}};
  } else {
    planners = {{opt.planner, opt.planner == "aware" ? 100.0 : 0.0}};
  }

  SimPlannerOptions popt;
  popt.backend = backend;
  popt.config.candidates = opt.candidates;
  popt.config.threads = opt.threads;
  popt.verbose = opt.verbose;

  std::vector<sim::SimResult> results;
  for (const auto& [label, k_perc] : planners) {
    sim::SimOptions so = sim::DefaultSimOptions(*world);
    so.planner = label;
    so.k_perc = k_perc;
    so.runs = opt.runs;
    so.seed = opt.seed;
    so.world_seed = opt.world_seed;
    if (opt.exposure_ms >= 0.0) so.features.camera.exposure_s = opt.exposure_ms * 1e-3;
    if (opt.max_duration_s > 0.0) so.max_duration_s = opt.max_duration_s;
    ThrowIfError(so.Validate());
    std::fprintf(stderr, "sim: %s, planner %s (k_perc %g), exposure %.3g ms, %d run(s), seed %llu\n",
                 opt.world.c_str(), label.c_str(), k_perc, so.features.camera.exposure_s * 1e3, so.runs,
                 static_cast<unsigned long long>(so.seed));
    auto r = sim::RunSimulation(*world, so, MakeSimPlanner(popt), [&](const std::string& line) {
      std::fprintf(stderr, "sim: [%s] %s\n", label.c_str(), line.c_str());
    });
    if (!r.ok()) throw std::runtime_error(r.status().message());
    results.push_back(std::move(r).value());
  }
  const core::Status written = sim::WriteSimOutputs(opt.out, *world, results);
  if (!written.ok()) throw UsageError("--out: " + written.message());
  std::fprintf(stderr, "sim: wrote %s/metrics.json, report.md and plots\n", opt.out.c_str());
  PrintJson(sim::MetricsDocument(results)["summary"]);
  return 0;
}

}  // namespace paplan::tools
