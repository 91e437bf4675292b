#include "paplan/core/cost_scenario.h"

#include <nlohmann/json.hpp>
#include <utility>

#include "paplan/core/json_reader.h"
#include "paplan/core/json_text.h"
#include "paplan/core/limits.h"

namespace paplan::core {

namespace {

// The value, or its error thrown again as the FieldError it was (the message names the field).
template <typename T>
T Unwrap(Expected<T> e) {
  if (!e.ok()) throw FieldError(e.status().message());
  return std::move(*e);
}

CandidateSpec ReadCandidate(const nlohmann::json& j, std::size_t i) {
  const JsonObject c(j, "candidates[" + std::to_string(i) + "]");
  c.RejectUnknown({"p0", "v0", "a0", "pf", "T", "yaw0"});
  CandidateSpec spec;
  spec.p0 = c.Vector3("p0", limits::kMaxPosition);
  spec.v0 = c.Vector3("v0", spec.v0, limits::kMaxVelocity);
  spec.a0 = c.Vector3("a0", spec.a0, limits::kMaxAcceleration);
  spec.pf = c.Vector3("pf", limits::kMaxPosition);
  spec.T = c.Number("T");
  if (!(spec.T > 0.0 && spec.T <= limits::kMaxDuration))
    c.Fail("T", "must be in (0, " + NumberText(limits::kMaxDuration) + "], got " + NumberText(spec.T));
  if (c.Has("yaw0")) {
    spec.has_yaw0 = true;
    spec.yaw0 = c.Number("yaw0", 0.0, -limits::kMaxYaw, limits::kMaxYaw);
  }
  return spec;
}

void CheckCandidateCount(std::size_t n) {
  if (n > limits::kMaxCostCandidates)
    throw FieldError("candidates: " + std::to_string(n) + " candidates, more than the limit of " +
                     std::to_string(limits::kMaxCostCandidates));
}

// N = ceil(T / sample_dt) per candidate (SPEC §6), bounded.
void CheckSampleCounts(const CostScenario& s) {
  for (std::size_t i = 0; i < s.candidates.size(); ++i) {
    const double T = s.candidates[i].T;
    if (limits::SampleCount(T, s.perception.sample_dt) > limits::kMaxSamplesPerCandidate)
      throw FieldError("candidates[" + std::to_string(i) + "].T: " + NumberText(T) + " s at perception.sample_dt " +
                       NumberText(s.perception.sample_dt) + " s gives " + NumberText(limits::SampleCount(T, s.perception.sample_dt)) +
                       " samples, more than the limit of " + std::to_string(limits::kMaxSamplesPerCandidate));
  }
}

// Everything but the candidates' elements.
CostScenario ReadScenario(const JsonObject& o) {
  o.RejectUnknown({"camera", "perception", "goal", "features", "candidates", "yaw_hold_radius"});
  CostScenario s;
  s.camera = Unwrap(ParseCamera(o.Raw("camera"), o.Field("camera")));
  if (o.Has("perception")) s.perception = Unwrap(ParsePerception(o.Raw("perception"), o.Field("perception")));
  s.goal = o.Vector3("goal", limits::kMaxPosition);
  s.features = Unwrap(ParseFeatures(o.Raw("features"), o.Field("features")));
  s.yaw_hold_radius = o.Number("yaw_hold_radius", s.yaw_hold_radius, 0.0, limits::kMaxPosition);
  o.Array("candidates");
  return s;
}

}  // namespace

Expected<CostScenario> ParseCostScenario(const nlohmann::json& j) {
  return CatchFieldErrors<CostScenario>([&] {
    const JsonObject o(j, "");
    CostScenario s = ReadScenario(o);
    const auto& cands = o.Array("candidates");
    CheckCandidateCount(cands.size());
    s.candidates.reserve(cands.size());
    for (std::size_t i = 0; i < cands.size(); ++i) s.candidates.push_back(ReadCandidate(cands[i], i));
    CheckSampleCounts(s);
    return s;
  });
}

Expected<CostScenario> LoadCostScenario(const std::string& path) {
  std::vector<CandidateSpec> specs;
  const ElementSink sink = [&](std::size_t i, const nlohmann::json& element) {
    CheckCandidateCount(i + 1);
    specs.push_back(ReadCandidate(element, i));
  };
  auto doc = ReadJsonFile(path, "candidates", &sink);
  if (!doc.ok()) return doc.status();
  return CatchFieldErrors<CostScenario>([&] {
    CostScenario s = ReadScenario(JsonObject(doc.value(), ""));
    s.candidates = std::move(specs);
    CheckSampleCounts(s);
    return s;
  });
}

}  // namespace paplan::core
