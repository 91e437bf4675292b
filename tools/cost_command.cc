// `paplan cost SCENARIO.json`: perception and speed cost of given candidates (SPEC §9).
#include <algorithm>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>

#include "cli_common.h"
#include "commands.h"
#include "paplan/core/config.h"
#include "paplan/core/cost_scenario.h"
#include "paplan/core/json_reader.h"
#include "paplan/kernels/perception_engine.h"
#include "paplan/scheduler/cost_evaluation.h"

namespace paplan::tools {

namespace {

// Candidates per evaluation: the output is written chunk by chunk, so that memory does not grow
// with the candidate count. Each chunk is one CandidateBatch, whose float origin is its first
// candidate's start (perception_kernels.h); a multiple of every SIMD width.
constexpr std::size_t kChunk = 1024;

// Writes one element of the top-level "candidates" array as dump(2) of the whole document
// would: its lines indented by two levels.
void WriteElement(const nlohmann::json& j, bool first) {
  std::string text = j.dump(2);
  std::string out = first ? "    " : ",\n    ";
  out.reserve(out.size() + text.size() + text.size() / 8);
  for (const char c : text) {
    out += c;
    if (c == '\n') out += "    ";
  }
  std::cout.write(out.data(), static_cast<std::streamsize>(out.size()));
}

}  // namespace

int RunCost(const CostOptions& opt) {
  // The backend is picked once, before any input is read (SPEC §9: default = fastest available).
  const kernels::Backend backend = ResolveBackend(opt.backend);
  auto engine = kernels::MakePerceptionEngine(backend);
  if (!engine.ok())
    throw UsageError(std::string("--backend ") + kernels::ToString(backend) + ": not available (" +
                     engine.status().message() + ")");
  // The candidates are read one by one as the file is parsed (config.h).
  core::CostScenario sc = ValueOrThrow(core::LoadCostScenario(opt.scenario_path));
  // Every input error is found before the first byte of output (cli_common.h): the scene is
  // checked here, and the candidates were checked by the parser.
  ThrowIfError((*engine)->SetScene(sc.camera, sc.perception, sc.features));

  // The same document as PrintJson of {"candidates": [...]} would write, built as it goes.
  std::vector<core::CandidateSpec> all = std::move(sc.candidates);
  if (all.empty()) {
    PrintJson(nlohmann::json{{"candidates", nlohmann::json::array()}});
    return 0;
  }
  std::cout << "{\n  \"candidates\": [\n";
  for (std::size_t begin = 0; begin < all.size(); begin += kChunk) {
    const std::size_t end = std::min(all.size(), begin + kChunk);
    sc.candidates.assign(all.begin() + static_cast<std::ptrdiff_t>(begin), all.begin() + static_cast<std::ptrdiff_t>(end));
    const auto costs = scheduler::EvaluateCostScenario(sc, **engine);
    if (!costs.ok()) throw std::runtime_error("perception: " + costs.status().message());
    for (std::size_t i = 0; i < costs->size(); ++i) WriteElement(CandidateJson((*costs)[i]), begin + i == 0);
  }
  std::cout << "\n  ]\n}\n";
  std::cout.flush();
  return 0;
}

}  // namespace paplan::tools
