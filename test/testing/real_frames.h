// The real RGB-D frames of test/data/rgbd-frames (640×480, fx = fy = 585, cx = 320, cy = 240,
// 16UC1 millimetres; frames 150–199), for tests and benchmarks. The frames ship with the
// repository (test/data/rgbd-frames/README.md), so a missing frame is a failure, never a skip.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "paplan/core/camera.h"
#include "paplan/core/depth_image.h"

namespace paplan::testing {

inline constexpr int kFirstRealFrame = 150, kEndRealFrame = 200;  // [first, end)

inline std::filesystem::path RealFramesDir() {
  return std::filesystem::path(PAPLAN_DATA_DIR) / "rgbd-frames";
}

// True when the frames are there. They always should be: when they are not, this says which file
// is missing and aborts the calling test (a red test, not a skipped one).
inline bool HaveRealFrames() {
  for (int index = kFirstRealFrame; index < kEndRealFrame; ++index) {
    char name[64];
    std::snprintf(name, sizeof name, "frame-%06d.depth.png", index);
    const std::filesystem::path path = RealFramesDir() / name;
    if (!std::filesystem::exists(path)) {
      std::fprintf(stderr, "real RGB-D frame missing: %s (the frames ship in test/data/rgbd-frames)\n",
                   path.string().c_str());
      std::abort();
    }
  }
  return true;
}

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
