// `paplan cost SCENARIO.json`: perception and speed cost of given candidates (SPEC §9).
#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "commands.h"
#include "paplan/core/config.h"
#include "paplan/core/json_reader.h"
#include "paplan/kernels/perception_engine.h"
#include "paplan/scheduler/cost_evaluation.h"

namespace paplan::tools {

int RunCost(const CostOptions& opt) {
  // The backend is picked once, before any input is read (SPEC §9: default = fastest available).
  const kernels::Backend backend = ResolveBackend(opt.backend);
  auto engine = kernels::MakePerceptionEngine(backend);
  if (!engine.ok())
    throw UsageError(std::string("--backend ") + kernels::ToString(backend) + ": not available (" +
                     engine.status().message() + ")");
  const nlohmann::json doc = ValueOrThrow(core::ReadJsonFile(opt.scenario_path));
  const core::CostScenario sc = ValueOrThrow(core::ParseCostScenario(doc));
  const auto costs = ValueOrThrow(scheduler::EvaluateCostScenario(sc, **engine));

  PrintJson(CostJson(costs));
  return 0;
}

}  // namespace paplan::tools
