// The real RGB-D frames of test/data/rgbd-frames (640×480, fx = fy = 585, cx = 320, cy = 240,
// 16UC1 millimetres; frames 150–199), for tests and benchmarks. The frames ship with the
// repository (test/data/rgbd-frames/README.md), so a missing frame is a failure, never a skip.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "paplan/core/camera.h"
#include "paplan/core/depth_image.h"
#include "paplan/core/types.h"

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

// The frames as a flight: the 50 frames with their recorded poses, as `paplan run`'s kitchen
// stream (run_command_test) and the frame benchmark's BM_Frame_KitchenStream both play them.
struct KitchenFrame {
  int index = 0;        // the frame's number (150–199)
  double t = 0.0;       // s, at the dataset's 30 Hz
  core::Vec3 p, v;      // the body's position and velocity (central differences), world
  core::Mat3 R_WB;      // the body's attitude (8-digit poses: orthonormal to ~1.5e-4 only)
  std::vector<core::Vec3> features;  // 150 points lifted from the frame's valid depth, world
};
struct KitchenSequence {
  core::Vec3 goal;  // 5 m ahead of the first camera
  std::vector<KitchenFrame> frames;  // empty when a pose or a depth frame cannot be read
};

// The dataset's world has the axes of a level camera (x right, y down, z forward), so the
// poses are first expressed in a z-up world by the fixed rotation R_BC of the forward mount
// (x forward, y left, z up; gravity along −z, as the planner's feasibility assumes), then
// R_WB = R_WC R_BC⁻¹. Features: 150 valid pixels (0.3–10 m) drawn with the frame's number as
// the seed, as the frame benchmark's RealScenes draws them.
inline KitchenSequence LoadKitchenSequence() {
  const core::Camera cam = RealFrameCamera();
  core::DepthPolicy policy;
  policy.invalid = core::InvalidDepthPolicy::kMaxRange;
  constexpr double kRateHz = 30.0;
  std::vector<core::Mat3> R;
  std::vector<core::Vec3> p;
  for (int k = kFirstRealFrame; k < kEndRealFrame; ++k) {
    char name[64];
    std::snprintf(name, sizeof name, "frame-%06d.pose.txt", k);
    std::ifstream in(RealFramesDir() / name);  // a 4×4 camera-to-world pose
    double m[16];
    for (double& x : m)
      if (!(in >> x)) return {};
    core::Mat3 R_WC;
    R_WC << m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10];
    const core::Vec3 t_WC = cam.R_BC * core::Vec3(m[3], m[7], m[11]);  // into the z-up world
    R_WC = cam.R_BC * R_WC;
    R.push_back(R_WC * cam.R_BC.transpose());
    p.push_back(t_WC - R.back() * cam.t_BC);
  }
  KitchenSequence seq;
  seq.goal = p.front() + 5.0 * (R.front() * cam.R_BC).col(2);
  const int n = static_cast<int>(p.size());
  for (int i = 0; i < n; ++i) {
    KitchenFrame f;
    f.index = kFirstRealFrame + i;
    f.t = i / kRateHz;
    const int lo = std::max(0, i - 1), hi = std::min(n - 1, i + 1);
    f.p = p[i];
    f.v = (p[hi] - p[lo]) * (kRateHz / (hi - lo));
    f.R_WB = R[i];
    auto depth = LoadRealDepth(f.index, policy);
    if (!depth.ok()) return {};
    const core::Mat3 R_WC = R[i] * cam.R_BC;
    std::mt19937_64 rng(static_cast<std::uint64_t>(f.index));
    std::uniform_int_distribution<int> pu(0, cam.width - 1), pv(0, cam.height - 1);
    for (int tries = 0; f.features.size() < 150 && tries < 100000; ++tries) {
      const int u = pu(rng), vv = pv(rng);
      const float d = depth->at(u, vv);
      if (!(d > 0.3f && d < 10.0f)) continue;
      f.features.push_back(R_WC * cam.Deproject(u, vv, d) + p[i] + R[i] * cam.t_BC);
    }
    seq.frames.push_back(std::move(f));
  }
  return seq;
}

}  // namespace paplan::testing
