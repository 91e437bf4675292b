// The planner configuration (FRAME.json's "planner", config.h): any bytes give a config whose
// every value lies within limits.h, or an error naming a field.
#include <cmath>

#include "fuzz_common.h"
#include "paplan/core/config.h"
#include "paplan/core/json_text.h"
#include "paplan/core/limits.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace paplan::core;
  auto doc = ParseJsonText(paplan::fuzz::Text(data, size), "fuzz");
  if (!doc.ok()) return 0;
  auto c = ParsePlannerConfig(doc.value(), "planner");
  if (!c.ok()) {
    if (c.status().message().empty()) std::abort();
    return 0;
  }
  // What the readers promise to everything downstream.
  const double n = std::ceil(c->sampling.T_max / c->perception.sample_dt - 1e-9);
  if (!(n <= limits::kMaxSamplesPerCandidate)) std::abort();
  if (c->threads < 0 || c->threads > limits::kMaxThreads) std::abort();
  if (!(c->sampling.depth_max <= limits::kMaxDepth) || !(c->sampling.T_max <= limits::kMaxDuration)) std::abort();
  if (c->candidates < 0 || c->candidates > limits::kMaxPlanCandidates) std::abort();
  return 0;
}
