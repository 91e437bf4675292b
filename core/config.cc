#include "paplan/core/config.h"

#include <nlohmann/json.hpp>

#include "paplan/core/json_reader.h"

namespace paplan::core {

namespace {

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
  c.width = static_cast<int>(o.Integer("width", -1, 1));
  c.height = static_cast<int>(o.Integer("height", -1, 1));
  if (!o.Has("width")) o.Fail("width", "missing required field");
  if (!o.Has("height")) o.Fail("height", "missing required field");
  c.exposure_s = o.Number("exposure_s", c.exposure_s);
  c.sigma_px = o.Number("sigma_px", c.sigma_px);
  c.R_BC = o.Matrix3("R_BC", c.R_BC);
  c.t_BC = o.Vector3("t_BC", c.t_BC);
  c.z_min = o.Number("z_min", c.z_min);
  c.z_max = o.Number("z_max", c.z_max);
  const Status s = c.Validate(o.path().c_str());
  if (!s.ok()) throw FieldError(s.message());
  return c;
}

PerceptionConfig ReadPerception(const JsonObject& o) {
  o.RejectUnknown({"sample_dt", "min_visible_features"});
  PerceptionConfig p;
  p.sample_dt = o.PositiveNumber("sample_dt", p.sample_dt);
  p.min_visible_features = static_cast<int>(o.Integer("min_visible_features", p.min_visible_features, 1));
  return p;
}

std::vector<Vec3> ReadFeatures(const nlohmann::json& j, const std::string& path) {
  if (!j.is_array()) throw FieldError(path + ": expected an array of [x, y, z] points");
  std::vector<Vec3> out;
  out.reserve(j.size());
  for (std::size_t i = 0; i < j.size(); ++i) out.push_back(Vector3At(j[i], path + "[" + std::to_string(i) + "]"));
  return out;
}

void Range2(const JsonObject& o, const char* key, double* lo, double* hi, double min_lo) {
  if (!o.Has(key)) return;
  const auto& j = o.Array(key);
  if (j.size() != 2) o.Fail(key, "expected [min, max], got " + std::to_string(j.size()) + " elements");
  const double a = NumberAt(j[0], o.Field(key) + "[0]");
  const double b = NumberAt(j[1], o.Field(key) + "[1]");
  if (!(a >= min_lo) || !(b >= a)) o.Fail(key, "expected " + std::to_string(min_lo) + " <= min <= max");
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

Expected<PlannerConfig> ParsePlannerConfig(const nlohmann::json& j, const std::string& path) {
  return Guard<PlannerConfig>([&] {
    const JsonObject o(j, path);
    o.RejectUnknown({"k_perc", "seed", "threads", "candidates", "budget_ms", "prune", "safety_net", "radius_true",
                     "radius_plan", "min_check_depth", "invalid_depth", "invalid_depth_m", "max_range_m",
                     "f_min", "f_max", "w_max", "v_max", "z_floor", "depth_range", "T_range", "sample_dt",
                     "min_visible_features", "yaw_hold_radius", "yaw_mode", "goal_tolerance",
                     "edge_margin_px", "goal_candidates", "rescue_candidates"});
    PlannerConfig c;
    c.k_perc = o.Number("k_perc", c.k_perc);
    if (c.k_perc < 0.0) o.Fail("k_perc", "must be >= 0");
    c.seed = static_cast<std::uint64_t>(o.Integer("seed", 0, 0));
    c.threads = static_cast<int>(o.Integer("threads", 0, 0));
    c.candidates = o.Integer("candidates", 0, 1);
    c.budget_ms = o.Has("budget_ms") ? o.PositiveNumber("budget_ms", 1.0) : 0.0;
    if (o.Has("candidates") && o.Has("budget_ms"))
      o.Fail("budget_ms", "give either planner.candidates (deterministic mode) or planner.budget_ms, not both");
    c.prune = o.Bool("prune", c.prune);
    c.safety_net = o.Bool("safety_net", c.safety_net);
    c.radius_true = o.PositiveNumber("radius_true", c.radius_true);
    c.radius_plan = o.PositiveNumber("radius_plan", c.radius_plan);
    if (c.radius_plan < c.radius_true) o.Fail("radius_plan", "must be >= planner.radius_true");
    c.min_check_depth = o.PositiveNumber("min_check_depth", c.min_check_depth);
    const std::string pol = o.String("invalid_depth", ToString(c.depth.invalid));
    if (!ParseInvalidDepthPolicy(pol, &c.depth.invalid))
      o.Fail("invalid_depth", "expected occupied, max_range or free, got \"" + pol + "\"");
    c.depth.invalid_depth_m = o.PositiveNumber("invalid_depth_m", c.depth.invalid_depth_m);
    c.depth.max_range_m = o.PositiveNumber("max_range_m", c.depth.max_range_m);
    c.limits.f_min = o.Number("f_min", c.limits.f_min);
    if (c.limits.f_min < 0.0) o.Fail("f_min", "must be >= 0");
    c.limits.f_max = o.Number("f_max", c.limits.f_max);
    if (!(c.limits.f_max > c.limits.f_min)) o.Fail("f_max", "must be > planner.f_min");
    c.limits.w_max = o.PositiveNumber("w_max", c.limits.w_max);
    c.v_max = o.PositiveNumber("v_max", c.v_max);
    if (o.Has("z_floor")) {
      c.has_floor = true;
      c.z_floor = o.Number("z_floor");
    }
    Range2(o, "depth_range", &c.sampling.depth_min, &c.sampling.depth_max, 1e-6);
    Range2(o, "T_range", &c.sampling.T_min, &c.sampling.T_max, 1e-3);
    c.sampling.edge_margin_px = o.Number("edge_margin_px", c.sampling.edge_margin_px);
    if (c.sampling.edge_margin_px < 0.0) o.Fail("edge_margin_px", "must be >= 0");
    c.perception.sample_dt = o.PositiveNumber("sample_dt", c.perception.sample_dt);
    c.perception.min_visible_features =
        static_cast<int>(o.Integer("min_visible_features", c.perception.min_visible_features, 1));
    c.yaw_hold_radius = o.Number("yaw_hold_radius", c.yaw_hold_radius);
    if (c.yaw_hold_radius < 0.0) o.Fail("yaw_hold_radius", "must be >= 0");
    const std::string yaw_mode = o.String("yaw_mode", ToString(c.yaw_mode));
    if (!ParseYawMode(yaw_mode, &c.yaw_mode)) o.Fail("yaw_mode", "expected goal or velocity, got \"" + yaw_mode + "\"");
    c.goal_tolerance = o.PositiveNumber("goal_tolerance", c.goal_tolerance);
    c.goal_candidates = static_cast<int>(o.Integer("goal_candidates", c.goal_candidates, 0));
    if (c.goal_candidates > 64) o.Fail("goal_candidates", "must be <= 64 (one batch)");
    c.rescue_candidates = static_cast<int>(o.Integer("rescue_candidates", c.rescue_candidates, 0));
    if (c.rescue_candidates > 1024) o.Fail("rescue_candidates", "must be <= 1024");
    return c;
  });
}

Expected<CostScenario> ParseCostScenario(const nlohmann::json& j) {
  return Guard<CostScenario>([&] {
    const JsonObject o(j, "");
    o.RejectUnknown({"camera", "perception", "goal", "features", "candidates", "yaw_hold_radius"});
    CostScenario s;
    s.camera = ReadCamera(o.Object("camera"));
    if (o.Has("perception")) s.perception = ReadPerception(o.Object("perception"));
    s.goal = o.Vector3("goal");
    s.features = ReadFeatures(o.Raw("features"), "features");
    s.yaw_hold_radius = o.Number("yaw_hold_radius", s.yaw_hold_radius);
    if (s.yaw_hold_radius < 0.0) o.Fail("yaw_hold_radius", "must be >= 0");
    const auto& cands = o.Array("candidates");
    for (std::size_t i = 0; i < cands.size(); ++i) {
      const JsonObject c(cands[i], "candidates[" + std::to_string(i) + "]");
      c.RejectUnknown({"p0", "v0", "a0", "pf", "T", "yaw0"});
      CandidateSpec spec;
      spec.p0 = c.Vector3("p0");
      spec.v0 = c.Vector3("v0", spec.v0);
      spec.a0 = c.Vector3("a0", spec.a0);
      spec.pf = c.Vector3("pf");
      spec.T = c.Number("T");
      if (!(spec.T > 0.0)) c.Fail("T", "must be > 0, got " + std::to_string(spec.T));
      if (c.Has("yaw0")) {
        spec.has_yaw0 = true;
        spec.yaw0 = c.Number("yaw0");
      }
      s.candidates.push_back(spec);
    }
    return s;
  });
}

}  // namespace paplan::core
