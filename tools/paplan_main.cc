// paplan: perception-aware trajectory planner. See docs/cli.md for the command reference.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <string>

#include "cli_common.h"
#include "commands.h"
#include "paplan/core/limits.h"
#include "paplan/core/planner_options.h"

namespace {

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// A finite number in [lo, hi] (or (lo, hi] when lo_open). CLI11's Range lets NaN through.
CLI::Validator FiniteIn(double lo, double hi, bool lo_open) {
  const std::string range = (lo_open ? "(" : "[") + Num(lo) + ", " + Num(hi) + "]";
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (end == text.c_str() || *end != '\0') return "expected a number, got " + text;
        if (!std::isfinite(v) || v > hi || v < lo || (lo_open && v == lo))
          return "must be a finite number in " + range + ", got " + text;
        return std::string();
      },
      "FINITE in " + range);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace paplan::tools;
  namespace limits = paplan::core::limits;
  const auto threads_range = CLI::Range(0LL, limits::kMaxThreads);
  CLI::App app{"paplan: perception-aware receding-horizon trajectory planning for VIO multicopters"};
  app.require_subcommand(1);

  CostOptions cost;
  auto* cost_cmd = app.add_subcommand("cost", "Perception and speed cost of given candidates (no collision check)");
  cost_cmd->add_option("scenario", cost.scenario_path, "SCENARIO.json")->required();
  cost_cmd->add_option("--backend", cost.backend, "scalar|simd|cuda (default: the fastest available)");

  PlanOptions plan;
  auto* plan_cmd = app.add_subcommand("plan", "Run one planning frame and print the choice and the counters");
  plan_cmd->add_option("frame", plan.frame_path, "FRAME.json")->required();
  plan_cmd->add_option("--threads", plan.threads, "Worker threads (default: planner.threads, 0 = all cores)")
      ->check(threads_range);
  plan_cmd->add_option("--backend", plan.backend, "scalar|simd|cuda (default: the fastest available)");

  StreamOptions run;
  auto* run_cmd = app.add_subcommand("run", "Streaming planner: frames as JSON lines in, one JSON line per frame out");
  run_cmd->add_option("input", run.input, "A JSON-lines file of frames, a directory of FRAME.json files, or - (stdin, the default)");
  run_cmd->add_option("--threads", run.threads, "Worker threads (default: planner.threads of the first frame, 0 = all cores)")
      ->check(CLI::NonNegativeNumber);
  run_cmd->add_option("--backend", run.backend, "scalar|simd|cuda (default: the fastest available)");
  run_cmd->add_flag("--print-config", run.print_config,
                    "Print the planner configuration the first frame resolves to, and plan nothing");

  SimCommandOptions simo;
  auto* sim_cmd = app.add_subcommand("sim", "Fly the closed loop in a simulated world; writes metrics, report and plots");
  sim_cmd->add_option("--world", simo.world, SimWorldHelp());
  sim_cmd->add_option("--planner", simo.planner,
                      "aware (the planner's k_perc: the flight profile's 30, the paper's 100), agnostic (k_perc = 0), or a FILE.json holding a "
                      "`planner` object as FRAME.json has it");
  sim_cmd->add_flag("--compare", simo.compare, "Run both planners and write the comparison table");
  sim_cmd->add_option("--k-perc", simo.k_perc, "The perception weight of --planner's runs (default: aware the planner's, agnostic 0)")
      ->check(CLI::Range(0.0, 1e6));
  auto* exposure_opt =
      sim_cmd->add_option("--exposure-ms", simo.exposure_ms, "Exposure time (default: the world's light level)")
          ->check(FiniteIn(0.0, limits::kMaxExposureS * 1e3, false));
  sim_cmd
      ->add_option_function<std::string>(
          "--exposure-sweep",
          [&simo](const std::string& list) {
            simo.exposure_sweep = list;
            simo.exposure_sweep_given = true;
          },
          "Comma-separated exposures in ms (e.g. 0.05,0.5,2,8,20): the runs at each, DIR/exp_<ms>/, "
          "DIR/sweep.json, sweep.md, sweep.png")
      ->excludes(exposure_opt);
  sim_cmd->add_option("--runs", simo.runs, "Flights per planner")->check(CLI::Range(1, 10000));
  sim_cmd->add_option("--seed", simo.seed, "Seed of the runs");
  sim_cmd->add_option("--world-seed", simo.world_seed, "Seed of the world's landmarks and trees");
  sim_cmd->add_option("--out", simo.out, "Output directory (required unless --print-config)");
  auto* sim_candidates = sim_cmd->add_option("--candidates", simo.candidates,
                                             "Candidates per frame (deterministic mode; default: the planner's, else 3000)")
                             ->check(CLI::Range(1LL, limits::kMaxPlanCandidates));
  sim_cmd->add_option("--budget-ms", simo.budget_ms,
                      "Plan each frame in budget mode, to this wall-clock budget in ms (not deterministic)")
      ->check(FiniteIn(0.0, limits::kMaxBudgetMs, true))
      ->excludes(sim_candidates);
  sim_cmd->add_option("--threads", simo.threads, "Worker threads (0 = all cores; default: the planner's)")
      ->check(threads_range);
  sim_cmd->add_option("--max-duration-s", simo.max_duration_s, "Flight time limit per run")
      ->check(FiniteIn(0.0, 3600.0, true));
  sim_cmd->add_flag("--verbose", simo.verbose, "Print the planner's counters for every frame");
  sim_cmd->add_option("--backend", simo.backend, "scalar|simd|cuda (default: the fastest available)");
  sim_cmd->add_option("--depth-sensor", simo.depth_sensor, "Depth sensor model: default|ideal|d435 (docs/simulator.md)");
  sim_cmd->add_option("--latency-frames", simo.latency_frames, "Planning latency in depth frames (default 0)")
      ->check(CLI::Range(0, 15));
  sim_cmd->add_option("--vio-map", simo.vio_map,
                      "estimated (triangulated from the estimated poses, default) or true (the world's landmarks: an "
                      "oracle without drift through the map)");
  sim_cmd->add_option("--vehicle", simo.vehicle, "perfect (tracks the plan exactly, default) or rigid (rigid body + geometric controller)");
  sim_cmd->add_option("--faults", simo.faults,
                      "Inject faults: CLASS[:KEY=VALUE,...];... with CLASS depth_drop|depth_blind|latency|vio_jump|"
                      "vio_reset|starve|gust|wind|all, e.g. 'depth_drop:p=0.05,burst=3;gust:rate=0.05,mps=2' "
                      "(docs/simulator.md, \"Faults\"; default: none)");
  sim_cmd->add_option("--profile", simo.profile, "The planner's profile: flight (the default) or paper (SPEC 10)");
  sim_cmd->add_flag("--print-config", simo.print_config,
                    "Print the planner configuration the options resolve to, and fly nothing");
  // One flag per planner option (core/planner_options.h, docs/configuration.md), read through
  // the same declaration as FRAME.json's `planner`. The runs' seed, the mode and the threads
  // have the flags above; k_perc has --k-perc.
  for (const paplan::core::PlannerOption& o : paplan::core::PlannerOptions()) {
    if (o.name == "seed" || o.name == "k_perc" || o.name == "candidates" || o.name == "budget_ms" ||
        o.name == "threads")
      continue;
    const std::string name = o.name;
    sim_cmd->add_option_function<std::string>(
        paplan::core::SimFlagName(name), [&simo, name](const std::string& v) { simo.planner_flags[name] = v; },
        o.help + (o.unit.empty() ? "" : " [" + o.unit + "]") + " (planner." + name + "; default: the profile's)");
  }
  ConfigOptions config;
  auto* config_cmd = app.add_subcommand("config", "Print the planner configuration a `planner` object resolves to");
  config_cmd->add_option("file", config.file, "A JSON file holding a `planner` object (default: {})");
  config_cmd->add_flag("--defaults", config.defaults, "The library's default configuration (core::PlannerConfig{})");
  config_cmd->add_flag("--markdown", config.markdown, "Print the configuration reference (docs/configuration.md)");

  DemoOptions demo;
  auto* demo_cmd = app.add_subcommand("demo", "Plan one frame of the built-in scene; print a table, draw a PNG");
  demo_cmd->add_option("--seed", demo.seed, "Seed of the scene's landmarks, depth noise and candidates");
  demo_cmd->add_option("--candidates", demo.candidates, "Candidates per plan")
      ->check(CLI::Range(1LL, limits::kMaxPlanCandidates));
  demo_cmd->add_option("--profile", demo.profile, "The planner's profile: flight (the default) or paper (SPEC 10)");
  demo_cmd->add_option("--png", demo.png, "Where to write the overlay (\"\" for none)");
  demo_cmd->add_option("--write-frame", demo.write_frame,
                       "Also write the frame (indoor light) as DIR/frame.json + DIR/depth.png, for `paplan plan`");
  demo_cmd->add_option("--backend", demo.backend, "scalar|simd|cuda (default: the fastest available)");

  VerifyOptions verify;
  auto* verify_cmd = app.add_subcommand("verify", "Compare pyramid collision verdicts with Embree on sampled candidates");
  verify_cmd->add_option("frame", verify.frame_path, "FRAME.json")->required();
  verify_cmd->add_option("--candidates", verify.candidates, "Number of candidates (SPEC §2 sampling)")
      ->check(CLI::Range(1LL, limits::kMaxPlanCandidates));
  verify_cmd->add_option("--seed", verify.seed, "Seed of the candidate sampler");
  verify_cmd->add_option("--backend", verify.backend, "scalar|simd|cuda (accepted; collision checking has one implementation)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "paplan: %s\n", e.what());
    return kExitBadInput;
  }

  try {
    if (*cost_cmd) return RunCost(cost);
    if (*plan_cmd) return RunPlan(plan);
    if (*run_cmd) return RunStream(run);
    if (*sim_cmd) return RunSim(simo);
    if (*demo_cmd) return RunDemo(demo);
    if (*config_cmd) return RunConfig(config);
    if (*verify_cmd) return RunVerify(verify);
  } catch (const UsageError& e) {
    std::fprintf(stderr, "paplan: %s\n", e.what());
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "paplan: internal error: %s\n", e.what());
    return 1;
  }
  return 1;
}
