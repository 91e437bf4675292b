// Pinhole camera with its mounting on the body (SPEC §1, §6).
//
// Camera frame C: x right, y down, z forward (OpenCV). u = fx X/Z + cx, v = fy Y/Z + cy, in
// pixels. R_BC rotates camera vectors into the body frame (FLU), t_BC is the camera centre in B.
#pragma once

#include "paplan/core/status.h"
#include "paplan/core/types.h"

namespace paplan::core {

// The forward-looking mount: camera z along body x, camera x along body −y (SPEC §1).
Mat3 ForwardCameraRotation();

struct Camera {
  double fx = 386.0, fy = 386.0;  // px
  double cx = 320.0, cy = 240.0;  // px
  int width = 640, height = 480;  // px
  double exposure_s = 0.008;      // t_exp, s (8 ms: indoor)
  double sigma_px = 3.0;          // σ_n, px
  Mat3 R_BC = ForwardCameraRotation();
  Vec3 t_BC = Vec3::Zero();       // m, in B
  double z_min = 0.1, z_max = 20.0;  // visibility depth range, m

  // Finite, positive intrinsics, a proper rotation R_BC, z_min < z_max. field_prefix names
  // the JSON object in the message (e.g. "camera").
  Status Validate(const char* field_prefix = "camera") const;

  Vec2 Project(const Vec3& p_C) const { return Vec2(fx * p_C.x() / p_C.z() + cx, fy * p_C.y() / p_C.z() + cy); }
  // The camera-frame point at depth Z (along the optical axis) that projects to (u, v).
  Vec3 Deproject(double u, double v, double depth) const {
    return Vec3((u - cx) * depth / fx, (v - cy) * depth / fy, depth);
  }
  bool InImage(double u, double v) const { return u >= 0.0 && u < width && v >= 0.0 && v < height; }
  // A pixel rectangle [u0, u1] × [v0, v1] that holds the image of the ball B(p_C, r): the image
  // of its bounding box, whose extremes of x/z and y/z lie at the box's corners; unbounded
  // (±∞) when the ball reaches the camera's plane (p_C.z() − r ≤ 0).
  void BallImageBounds(const Vec3& p_C, double r, double* u0, double* u1, double* v0, double* v1) const;
};

}  // namespace paplan::core
