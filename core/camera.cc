#include "paplan/core/camera.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace paplan::core {

Mat3 ForwardCameraRotation() {
  Mat3 r;
  // Columns are the camera axes in B: x_C = −y_B, y_C = −z_B, z_C = x_B.
  r.col(0) = Vec3(0.0, -1.0, 0.0);
  r.col(1) = Vec3(0.0, 0.0, -1.0);
  r.col(2) = Vec3(1.0, 0.0, 0.0);
  return r;
}

namespace {

std::string Field(const char* prefix, const char* name) { return std::string(prefix) + "." + name; }

}  // namespace

Status Camera::Validate(const char* p) const {
  auto bad = [&](const char* name, const std::string& why) {
    return Status::InvalidArgument(Field(p, name) + ": " + why);
  };
  auto num = [](double v) {
    std::ostringstream s;
    s << v;
    return s.str();
  };
  const std::pair<const char*, double> positive[] = {{"fx", fx}, {"fy", fy}, {"sigma_px", sigma_px}};
  for (const auto& [name, v] : positive)
    if (!(std::isfinite(v) && v > 0.0)) return bad(name, "must be a finite number > 0, got " + num(v));
  if (!(std::isfinite(cx))) return bad("cx", "must be finite, got " + num(cx));
  if (!(std::isfinite(cy))) return bad("cy", "must be finite, got " + num(cy));
  if (width <= 0) return bad("width", "must be > 0, got " + std::to_string(width));
  if (height <= 0) return bad("height", "must be > 0, got " + std::to_string(height));
  if (!(std::isfinite(exposure_s) && exposure_s >= 0.0))
    return bad("exposure_s", "must be a finite number >= 0, got " + num(exposure_s));
  if (!(std::isfinite(z_min) && z_min > 0.0)) return bad("z_min", "must be > 0, got " + num(z_min));
  if (!(std::isfinite(z_max) && z_max > z_min))
    return bad("z_max", "must be finite and > z_min, got " + num(z_max));
  if (!R_BC.allFinite() || !(R_BC.transpose() * R_BC - Mat3::Identity()).isZero(1e-6) ||
      std::fabs(R_BC.determinant() - 1.0) > 1e-6)
    return bad("R_BC", "must be a rotation matrix (orthonormal, det +1)");
  if (!t_BC.allFinite()) return bad("t_BC", "must be finite");
  return Status::Ok();
}

void Camera::BallImageBounds(const Vec3& p, double r, double* u0, double* u1, double* v0, double* v1) const {
  const double inf = std::numeric_limits<double>::infinity();
  if (!(p.z() - r > 1e-9)) {
    *u0 = *v0 = -inf;
    *u1 = *v1 = inf;
    return;
  }
  double xl = inf, xh = -inf, yl = inf, yh = -inf;
  for (const double z : {p.z() - r, p.z() + r}) {
    for (const double x : {p.x() - r, p.x() + r}) {
      xl = std::min(xl, x / z);
      xh = std::max(xh, x / z);
    }
    for (const double y : {p.y() - r, p.y() + r}) {
      yl = std::min(yl, y / z);
      yh = std::max(yh, y / z);
    }
  }
  *u0 = fx * xl + cx;
  *u1 = fx * xh + cx;
  *v0 = fy * yl + cy;
  *v1 = fy * yh + cy;
}

}  // namespace paplan::core
