// The `paplan` subcommands. Each returns the process exit code and throws UsageError for bad
// input (see cli_common.h).
#pragma once

#include <string>

namespace paplan::tools {

struct CostOptions {
  std::string scenario_path;
  std::string backend;  // "" = fastest available
};
int RunCost(const CostOptions& opt);

struct PlanOptions {
  std::string frame_path;
  int threads = -1;     // -1: planner.threads from the file
  std::string backend;  // "" = fastest available
};
int RunPlan(const PlanOptions& opt);

struct DemoOptions {
  unsigned long long seed = 1;
};
int RunDemo(const DemoOptions& opt);

// `paplan verify FRAME.json --candidates N --seed S` (issue 3): pyramid verdicts against Embree.
struct VerifyOptions {
  std::string frame_path;
  long long candidates = 1000;
  unsigned long long seed = 0;
  std::string backend;  // scalar|simd|cuda: accepted (SPEC §9); collision has one implementation
};
int RunVerify(const VerifyOptions& opt);

}  // namespace paplan::tools
