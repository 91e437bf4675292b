#include "paplan/core/config.h"

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "paplan/core/json_reader.h"
#include "paplan/core/limits.h"

namespace paplan::core {

namespace {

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
  if (!(c.fx <= limits::kMaxFocalPx)) o.Fail("fx", "must be <= " + NumberText(limits::kMaxFocalPx) + ", got " + NumberText(c.fx));
  if (!(c.fy <= limits::kMaxFocalPx)) o.Fail("fy", "must be <= " + NumberText(limits::kMaxFocalPx) + ", got " + NumberText(c.fy));
  if (!(std::fabs(c.cx) <= limits::kMaxFocalPx))
    o.Fail("cx", "must be in [-" + NumberText(limits::kMaxFocalPx) + ", " + NumberText(limits::kMaxFocalPx) + "], got " + NumberText(c.cx));
  if (!(std::fabs(c.cy) <= limits::kMaxFocalPx))
    o.Fail("cy", "must be in [-" + NumberText(limits::kMaxFocalPx) + ", " + NumberText(limits::kMaxFocalPx) + "], got " + NumberText(c.cy));
  if (!(c.exposure_s <= limits::kMaxExposureS))
    o.Fail("exposure_s", "must be <= " + NumberText(limits::kMaxExposureS) + ", got " + NumberText(c.exposure_s));
  if (!(c.sigma_px <= limits::kMaxSigmaPx))
    o.Fail("sigma_px", "must be <= " + NumberText(limits::kMaxSigmaPx) + ", got " + NumberText(c.sigma_px));
  if (!(c.z_max <= limits::kMaxDepth)) o.Fail("z_max", "must be <= " + NumberText(limits::kMaxDepth) + ", got " + NumberText(c.z_max));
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

}  // namespace

Expected<Camera> ParseCamera(const nlohmann::json& j, const std::string& path) {
  return CatchFieldErrors<Camera>([&] { return ReadCamera(JsonObject(j, path)); });
}

Expected<PerceptionConfig> ParsePerception(const nlohmann::json& j, const std::string& path) {
  return CatchFieldErrors<PerceptionConfig>([&] { return ReadPerception(JsonObject(j, path)); });
}

Expected<std::vector<Vec3>> ParseFeatures(const nlohmann::json& j, const std::string& path) {
  return CatchFieldErrors<std::vector<Vec3>>([&] { return ReadFeatures(j, path); });
}

const char* ToString(BlindZone b) { return b == BlindZone::kMemory ? "memory" : "unchecked"; }

bool ParseBlindZone(const std::string& s, BlindZone* out) {
  if (s == "memory") *out = BlindZone::kMemory;
  else if (s == "unchecked") *out = BlindZone::kUnchecked;
  else return false;
  return true;
}

}  // namespace paplan::core
