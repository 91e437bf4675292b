// The real RGB-D frames of ../shared/data/rgbd-frames (640×480, fx = fy = 585, cx = 320,
// cy = 240, 16UC1 millimetres; frames 150–199), for tests and benchmarks.
#pragma once

#include <cstdio>
#include <filesystem>
#include <string>

#include "paplan/core/camera.h"
#include "paplan/core/depth_image.h"

namespace paplan::testing {

inline constexpr int kFirstRealFrame = 150, kEndRealFrame = 200;  // [first, end)

inline std::filesystem::path RealFramesDir() {
  return std::filesystem::path(PAPLAN_DATA_DIR) / "rgbd-frames";
}

inline bool HaveRealFrames() { return std::filesystem::exists(RealFramesDir() / "frame-000150.depth.png"); }

// The depth camera of the frames. R_BC is left at the forward mount; callers whose world is the
// camera frame set it to the identity.
inline core::Camera RealFrameCamera() {
  core::Camera cam;
  cam.fx = cam.fy = 585.0;
  cam.cx = 320.0;
  cam.cy = 240.0;
  return cam;
}

// Frame `index` (150–199) under the policy.
inline core::Expected<core::DepthImage> LoadRealDepth(int index, const core::DepthPolicy& policy) {
  char name[64];
  std::snprintf(name, sizeof name, "frame-%06d.depth.png", index);
  return core::DepthImage::Load((RealFramesDir() / name).string(), 1e-3, policy);
}

}  // namespace paplan::testing
