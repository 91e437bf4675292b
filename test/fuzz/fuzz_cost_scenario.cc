// The `paplan cost` scenario parser (config.h), and for small accepted scenarios the float64
// perception cost itself, so that whatever the parser lets through is evaluated without UB.
#include <cmath>

#include "fuzz_common.h"
#include "paplan/core/cost_scenario.h"
#include "paplan/core/json_text.h"
#include "paplan/scheduler/cost_evaluation.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace paplan;
  auto doc = core::ParseJsonText(fuzz::Text(data, size), "fuzz");
  if (!doc.ok()) return 0;
  auto sc = core::ParseCostScenario(doc.value());
  if (!sc.ok()) return 0;
  if (sc->candidates.size() > 4 || sc->features.size() > 64) return 0;  // bounded work per input
  for (const auto& c : scheduler::EvaluateCostScenario(*sc)) {
    if (std::isnan(c.c_speed)) std::abort();
    if (c.samples.empty()) std::abort();
  }
  return 0;
}
