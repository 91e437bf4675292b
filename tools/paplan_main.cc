// paplan: perception-aware trajectory planner. See README.md for the command reference.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <iostream>

#include "cli_common.h"
#include "commands.h"

int main(int argc, char** argv) {
  using namespace paplan::tools;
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
      ->check(CLI::NonNegativeNumber);
  plan_cmd->add_option("--backend", plan.backend, "scalar|simd|cuda (default: the fastest available)");

  DemoOptions demo;
  auto* demo_cmd = app.add_subcommand("demo", "Evaluate the built-in scene and print a table");
  demo_cmd->add_option("--seed", demo.seed, "Seed of the built-in scene");

  VerifyOptions verify;
  auto* verify_cmd = app.add_subcommand("verify", "Compare pyramid collision verdicts with Embree on sampled candidates");
  verify_cmd->add_option("frame", verify.frame_path, "FRAME.json")->required();
  verify_cmd->add_option("--candidates", verify.candidates, "Number of candidates (SPEC §2 sampling)");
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
    if (*demo_cmd) return RunDemo(demo);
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
