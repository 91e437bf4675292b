#include "paplan/core/config.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "paplan/core/json_reader.h"
#include "paplan/core/limits.h"

namespace paplan::core {

namespace {

std::string Num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// SPEC §6's N = max(1, ceil(T / Δt − 1e-9)), in double and saturated, so that no ratio overflows.
double SampleCount(double T, double sample_dt) { return std::max(1.0, std::ceil(T / sample_dt - 1e-9)); }

// Runs a parser body that throws FieldError and turns the throw into a Status.
template <typename T, typename F>
Expected<T> Guard(F&& body) {
  try {
    return body();
  } catch (const FieldError& e) {
    return Status::InvalidArgument(e.what());
  } catch (const nlohmann::json::exception& e) {
    return Status::InvalidArgument(e.what());
  }
}

Camera ReadCamera(const JsonObject& o) {
  o.RejectUnknown({"fx", "fy", "cx", "cy", "width", "height", "exposure_s", "sigma_px", "R_BC", "t_BC",
                   "z_min", "z_max"});
  Camera c;
  c.fx = o.Number("fx");
  c.fy = o.Number("fy");
  c.cx = o.Number("cx");
  c.cy = o.Number("cy");
  if (!o.Has("width")) o.Fail("width", "missing required field");
  if (!o.Has("height")) o.Fail("height", "missing required field");
  c.width = static_cast<int>(o.Integer("width", -1, 1, limits::kMaxImageWidth));
  c.height = static_cast<int>(o.Integer("height", -1, 1, limits::kMaxImageHeight));
  c.exposure_s = o.Number("exposure_s", c.exposure_s);
  c.sigma_px = o.Number("sigma_px", c.sigma_px);
  c.R_BC = o.Matrix3("R_BC", c.R_BC);
  c.t_BC = o.Vector3("t_BC", c.t_BC, limits::kMaxMountOffset);
  c.z_min = o.Number("z_min", c.z_min);
  c.z_max = o.Number("z_max", c.z_max);
  const Status s = c.Validate(o.path().c_str());
  if (!s.ok()) throw FieldError(s.message());
  // Upper bounds (limits.h), after Validate has checked signs and finiteness.
  if (!(c.fx <= limits::kMaxFocalPx)) o.Fail("fx", "must be <= " + Num(limits::kMaxFocalPx) + ", got " + Num(c.fx));
  if (!(c.fy <= limits::kMaxFocalPx)) o.Fail("fy", "must be <= " + Num(limits::kMaxFocalPx) + ", got " + Num(c.fy));
  if (!(std::fabs(c.cx) <= limits::kMaxFocalPx))
    o.Fail("cx", "must be in [-" + Num(limits::kMaxFocalPx) + ", " + Num(limits::kMaxFocalPx) + "], got " + Num(c.cx));
  if (!(std::fabs(c.cy) <= limits::kMaxFocalPx))
    o.Fail("cy", "must be in [-" + Num(limits::kMaxFocalPx) + ", " + Num(limits::kMaxFocalPx) + "], got " + Num(c.cy));
  if (!(c.exposure_s <= limits::kMaxExposureS))
    o.Fail("exposure_s", "must be <= " + Num(limits::kMaxExposureS) + ", got " + Num(c.exposure_s));
  if (!(c.sigma_px <= limits::kMaxSigmaPx))
    o.Fail("sigma_px", "must be <= " + Num(limits::kMaxSigmaPx) + ", got " + Num(c.sigma_px));
  if (!(c.z_max <= limits::kMaxDepth)) o.Fail("z_max", "must be <= " + Num(limits::kMaxDepth) + ", got " + Num(c.z_max));
  return c;
}

PerceptionConfig ReadPerception(const JsonObject& o) {
  o.RejectUnknown({"sample_dt", "min_visible_features"});
  PerceptionConfig p;
  p.sample_dt = o.PositiveNumber("sample_dt", p.sample_dt, limits::kMaxDuration);
  p.min_visible_features = static_cast<int>(
      o.Integer("min_visible_features", p.min_visible_features, 1, static_cast<long long>(limits::kMaxFeatures)));
  return p;
}

std::vector<Vec3> ReadFeatures(const nlohmann::json& j, const std::string& path) {
  if (!j.is_array()) throw FieldError(path + ": expected an array of [x, y, z] points");
  if (j.size() > limits::kMaxFeatures)
    throw FieldError(path + ": " + std::to_string(j.size()) + " points, more than the limit of " +
                     std::to_string(limits::kMaxFeatures));
  std::vector<Vec3> out;
  out.reserve(j.size());
  for (std::size_t i = 0; i < j.size(); ++i)
    out.push_back(Vector3At(j[i], path + "[" + std::to_string(i) + "]", limits::kMaxPosition));
  return out;
}

void Range2(const JsonObject& o, const char* key, double* lo, double* hi, double min_lo, double max_hi) {
  if (!o.Has(key)) return;
  const auto& j = o.Array(key);
  if (j.size() != 2) o.Fail(key, "expected [min, max], got " + std::to_string(j.size()) + " elements");
  const double a = NumberAt(j[0], o.Field(key) + "[0]");
  const double b = NumberAt(j[1], o.Field(key) + "[1]");
  if (!(a >= min_lo) || !(b >= a) || !(b <= max_hi))
    o.Fail(key, "expected " + Num(min_lo) + " <= min <= max <= " + Num(max_hi) + ", got [" + Num(a) + ", " + Num(b) +
                    "]");
  *lo = a;
  *hi = b;
}

}  // namespace

Expected<Camera> ParseCamera(const nlohmann::json& j, const std::string& path) {
  return Guard<Camera>([&] { return ReadCamera(JsonObject(j, path)); });
}

Expected<PerceptionConfig> ParsePerception(const nlohmann::json& j, const std::string& path) {
  return Guard<PerceptionConfig>([&] { return ReadPerception(JsonObject(j, path)); });
}

Expected<std::vector<Vec3>> ParseFeatures(const nlohmann::json& j, const std::string& path) {
  return Guard<std::vector<Vec3>>([&] { return ReadFeatures(j, path); });
}

const char* ToString(BlindZone b) { return b == BlindZone::kMemory ? "memory" : "unchecked"; }

bool ParseBlindZone(const std::string& s, BlindZone* out) {
  if (s == "memory") *out = BlindZone::kMemory;
  else if (s == "unchecked") *out = BlindZone::kUnchecked;
  else return false;
  return true;
}

Expected<PlannerConfig> ParsePlannerConfig(const nlohmann::json& j, const std::string& path) {
  return Guard<PlannerConfig>([&] {
    const JsonObject o(j, path);
    o.RejectUnknown({"k_perc", "seed", "threads", "candidates", "budget_ms", "prune", "safety_net", "radius_true",
                     "radius_plan", "min_check_depth", "invalid_depth", "invalid_depth_m", "max_range_m",
                     "f_min", "f_max", "w_max", "v_max", "tilt_max_deg", "z_floor", "depth_range", "T_range",
                     "sample_dt",
                     "min_visible_features", "yaw_hold_radius", "yaw_mode", "goal_tolerance",
                     "edge_margin_px", "goal_candidates", "rescue_candidates", "blind_zone", "memory_frames",
                     "memory_keyframe_m", "memory_drift_per_m", "memory_keep_cleared", "launch_clearance", "way_out",
                     "sampling_attitude", "altitude_band", "rest_clearance", "rest_cost", "yaw_spread",
                     "yaw_rate_max"});
    PlannerConfig c;
    c.k_perc = o.Number("k_perc", c.k_perc, 0.0, limits::kMaxKPerc);
    c.seed = o.Unsigned("seed", 0);
    c.threads = static_cast<int>(o.Integer("threads", 0, 0, limits::kMaxThreads));
    c.candidates = o.Integer("candidates", 0, 1, limits::kMaxPlanCandidates);
    c.budget_ms = o.Has("budget_ms") ? o.PositiveNumber("budget_ms", 1.0, limits::kMaxBudgetMs) : 0.0;
    if (o.Has("candidates") && o.Has("budget_ms"))
      o.Fail("budget_ms", "give either planner.candidates (deterministic mode) or planner.budget_ms, not both");
    c.prune = o.Bool("prune", c.prune);
    c.safety_net = o.Bool("safety_net", c.safety_net);
    c.radius_true = o.Number("radius_true", c.radius_true, limits::kMinRadius, limits::kMaxRadius);
    c.radius_plan = o.Number("radius_plan", c.radius_plan, limits::kMinRadius, limits::kMaxRadius);
    if (c.radius_plan < c.radius_true) o.Fail("radius_plan", "must be >= planner.radius_true");
    c.min_check_depth = o.PositiveNumber("min_check_depth", c.min_check_depth, limits::kMaxDepth);
    const std::string pol = o.String("invalid_depth", ToString(c.depth.invalid));
    if (!ParseInvalidDepthPolicy(pol, &c.depth.invalid))
      o.Fail("invalid_depth", "expected occupied, max_range or free, got \"" + pol + "\"");
    c.depth.invalid_depth_m = o.PositiveNumber("invalid_depth_m", c.depth.invalid_depth_m, limits::kMaxDepth);
    c.depth.max_range_m = o.PositiveNumber("max_range_m", c.depth.max_range_m, limits::kMaxDepth);
    c.limits.f_min = o.Number("f_min", c.limits.f_min, 0.0, limits::kMaxAcceleration);
    c.limits.f_max = o.Number("f_max", c.limits.f_max, 0.0, limits::kMaxAcceleration);
    if (!(c.limits.f_max > c.limits.f_min)) o.Fail("f_max", "must be > planner.f_min");
    c.limits.w_max = o.PositiveNumber("w_max", c.limits.w_max, limits::kMaxBodyRate);
    c.v_max = o.PositiveNumber("v_max", c.v_max, limits::kMaxVelocity);
    if (o.Has("tilt_max_deg")) c.tilt_max = o.PositiveNumber("tilt_max_deg", 90.0, 90.0) * kPi / 180.0;
    if (o.Has("z_floor")) {
      c.has_floor = true;
      c.z_floor = o.Number("z_floor", 0.0, -limits::kMaxPosition, limits::kMaxPosition);
    }
    Range2(o, "depth_range", &c.sampling.depth_min, &c.sampling.depth_max, 1e-6, limits::kMaxDepth);
    Range2(o, "T_range", &c.sampling.T_min, &c.sampling.T_max, 1e-3, limits::kMaxDuration);
    c.sampling.edge_margin_px =
        o.Number("edge_margin_px", c.sampling.edge_margin_px, 0.0, static_cast<double>(limits::kMaxImageWidth));
    const std::string attitude = o.String("sampling_attitude", ToString(c.sampling.attitude));
    if (!ParseSamplingAttitude(attitude, &c.sampling.attitude))
      o.Fail("sampling_attitude", "expected body or level, got \"" + attitude + "\"");
    c.sampling.altitude_band =
        o.Has("altitude_band") ? o.PositiveNumber("altitude_band", 1.0, limits::kMaxPosition) : 0.0;
    c.perception.sample_dt = o.PositiveNumber("sample_dt", c.perception.sample_dt, limits::kMaxDuration);
    // N = ceil(T / sample_dt) samples per candidate (SPEC §6) is bounded through T_max.
    if (SampleCount(c.sampling.T_max, c.perception.sample_dt) > limits::kMaxSamplesPerCandidate)
      o.Fail("sample_dt", "gives ceil(T_max / sample_dt) = " + Num(std::ceil(c.sampling.T_max / c.perception.sample_dt)) +
                              " samples per candidate, more than the limit of " +
                              std::to_string(limits::kMaxSamplesPerCandidate) + " (T_max " +
                              Num(c.sampling.T_max) + " s): sample_dt must be >= " +
                              Num(c.sampling.T_max / limits::kMaxSamplesPerCandidate));
    c.perception.min_visible_features = static_cast<int>(o.Integer(
        "min_visible_features", c.perception.min_visible_features, 1, static_cast<long long>(limits::kMaxFeatures)));
    c.yaw_hold_radius = o.Number("yaw_hold_radius", c.yaw_hold_radius, 0.0, limits::kMaxPosition);
    const std::string yaw_mode = o.String("yaw_mode", ToString(c.yaw_mode));
    if (!ParseYawMode(yaw_mode, &c.yaw_mode))
      o.Fail("yaw_mode", "expected goal, velocity or aware, got \"" + yaw_mode + "\"");
    c.yaw_spread = o.Number("yaw_spread", c.yaw_spread, 0.0, kPi);
    c.yaw_rate_max = o.PositiveNumber("yaw_rate_max", c.yaw_rate_max, c.limits.w_max);
    c.goal_tolerance = o.PositiveNumber("goal_tolerance", c.goal_tolerance, limits::kMaxPosition);
    c.goal_candidates = static_cast<int>(o.Integer("goal_candidates", c.goal_candidates, 0, 64));  // one batch
    c.rescue_candidates = static_cast<int>(o.Integer("rescue_candidates", c.rescue_candidates, 0, 1024));
    c.way_out = o.Bool("way_out", c.way_out);
    c.rest_clearance = o.Number("rest_clearance", c.rest_clearance, 0.0, limits::kMaxPosition);
    c.rest_cost = o.Number("rest_cost", c.rest_cost, 0.0, limits::kMaxVelocity);
    const std::string blind = o.String("blind_zone", ToString(c.blind_zone));
    if (!ParseBlindZone(blind, &c.blind_zone)) o.Fail("blind_zone", "expected memory or unchecked, got \"" + blind + "\"");
    c.memory.frames = static_cast<int>(o.Integer("memory_frames", c.memory.frames, 0, limits::kMaxMemoryFrames));
    c.memory.keyframe_distance = o.PositiveNumber("memory_keyframe_m", c.memory.keyframe_distance, limits::kMaxPosition);
    c.memory.drift_per_m = o.Number("memory_drift_per_m", c.memory.drift_per_m, 0.0, 1.0);
    c.memory.keep_cleared = o.Bool("memory_keep_cleared", c.memory.keep_cleared);
    c.memory.launch_clearance = o.Number("launch_clearance", c.memory.launch_clearance, 0.0, limits::kMaxPosition);
    return c;
  });
}

namespace {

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
    c.Fail("T", "must be in (0, " + Num(limits::kMaxDuration) + "], got " + Num(spec.T));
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
    if (SampleCount(T, s.perception.sample_dt) > limits::kMaxSamplesPerCandidate)
      throw FieldError("candidates[" + std::to_string(i) + "].T: " + Num(T) + " s at perception.sample_dt " +
                       Num(s.perception.sample_dt) + " s gives " + Num(SampleCount(T, s.perception.sample_dt)) +
                       " samples, more than the limit of " + std::to_string(limits::kMaxSamplesPerCandidate));
  }
}

// Everything but the candidates' elements.
CostScenario ReadScenario(const JsonObject& o) {
  o.RejectUnknown({"camera", "perception", "goal", "features", "candidates", "yaw_hold_radius"});
  CostScenario s;
  s.camera = ReadCamera(o.Object("camera"));
  if (o.Has("perception")) s.perception = ReadPerception(o.Object("perception"));
  s.goal = o.Vector3("goal", limits::kMaxPosition);
  s.features = ReadFeatures(o.Raw("features"), "features");
  s.yaw_hold_radius = o.Number("yaw_hold_radius", s.yaw_hold_radius, 0.0, limits::kMaxPosition);
  o.Array("candidates");
  return s;
}

}  // namespace

Expected<CostScenario> ParseCostScenario(const nlohmann::json& j) {
  return Guard<CostScenario>([&] {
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
  return Guard<CostScenario>([&] {
    CostScenario s = ReadScenario(JsonObject(doc.value(), ""));
    s.candidates = std::move(specs);
    CheckSampleCounts(s);
    return s;
  });
}

}  // namespace paplan::core
