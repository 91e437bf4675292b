// Hand-built depth images and pyramids for the collision tests.
#pragma once

#include <functional>
#include <vector>

#include "paplan/core/camera.h"
#include "paplan/core/depth_image.h"
#include "paplan/core/pyramid.h"

namespace paplan::testing {

// A depth image drawn by a function of the pixel (u, v), in metres (0 = invalid), read under
// the given invalid-depth policy.
// RAPPIDS's 160×120 planning camera (f = 96.66 px, centred), forward mount.
inline core::Camera RappidsPlanningCamera() {
  core::Camera cam;
  cam.width = 160;
  cam.height = 120;
  cam.fx = cam.fy = 96.66;
  cam.cx = 80;
  cam.cy = 60;
  return cam;
}

inline core::DepthImage SceneFromFunction(const core::Camera& cam, const std::function<float(int, int)>& depth,
                                          core::InvalidDepthPolicy policy = core::InvalidDepthPolicy::kMaxRange) {
  std::vector<float> raw(static_cast<std::size_t>(cam.width) * cam.height);
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) raw[static_cast<std::size_t>(v) * cam.width + u] = depth(u, v);
  core::DepthPolicy p;
  p.invalid = policy;
  return core::DepthImage::FromMetres(cam.width, cam.height, raw, p);
}

// The pyramid over the pixel rectangle [x0, x1] × [y0, y1] with this base.
inline core::Pyramid MakePyramid(const core::Camera& cam, int x0, int x1, int y0, int y1, double base,
                                 double buffer_px = 1.0) {
  core::Pyramid P;
  P.x0 = x0;
  P.x1 = x1;
  P.y0 = y0;
  P.y1 = y1;
  P.base = base;
  P.SetFaces(cam.fx, cam.fy, cam.cx, cam.cy, buffer_px);
  return P;
}

}  // namespace paplan::testing
