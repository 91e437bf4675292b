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

  nlohmann::json out;
  out["candidates"] = nlohmann::json::array();
  for (const auto& c : costs) {
    nlohmann::json jc;
    jc["c_perc"] = NumberOrNull(c.c_perc);
    jc["c_speed"] = c.c_speed;
    jc["samples"] = nlohmann::json::array();
    for (const auto& s : c.samples) {
      nlohmann::json js;
      js["t"] = s.t;
      js["visible"] = s.visible;
      js["pos_std"] = s.degenerate ? nlohmann::json(nullptr)
                                   : nlohmann::json::array({s.pos_std.x(), s.pos_std.y(), s.pos_std.z()});
      jc["samples"].push_back(std::move(js));
    }
    out["candidates"].push_back(std::move(jc));
  }
  PrintJson(out);
  return 0;
}

}  // namespace paplan::tools
