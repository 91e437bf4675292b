// Seeded random perception scenes for the backend-equivalence tests (SPEC §6).
//
// A scene is a camera (optionally with a lever arm t_BC ≠ 0 and a tilted mount), an exposure,
// features in front of a vehicle and a batch of forward candidates, placed far from the world
// origin so that the float32 origin shift is exercised.
//
// Visibility near a boundary is ill-posed across precisions: a feature within float rounding
// of the image border or of z_min/z_max may be visible in float64 and not in float32. The
// generator therefore drops every feature that comes within kUvMarginPx of the image border or
// kZMarginM of a depth limit at any sampled pose (float64) of any candidate, so that visible
// counts must match exactly. `dropped` says how many went.
#pragma once

#include <cmath>
#include <random>
#include <vector>

#include "paplan/core/camera.h"
#include "paplan/core/candidate_batch.h"
#include "paplan/core/config.h"
#include "paplan/kernels/perception_reference.h"

namespace paplan::testing {

struct PerceptionScene {
  core::Camera camera;
  core::PerceptionConfig perception;
  core::Vec3 goal = core::Vec3::Zero();
  std::vector<core::Vec3> features;
  core::CandidateBatch batch;
  int dropped = 0;
};

struct PerceptionSceneSpec {
  int candidates = 16;
  int features = 150;
  double exposure_s = 0.008;
  bool lever_arm = false;     // t_BC ≠ 0 and a mount pitched down by 0.3 rad
  double T_min = 1.0, T_max = 2.5;
  core::Vec3 world_offset = core::Vec3(120.0, -45.0, 0.0);  // m, far from the origin
};

inline constexpr double kUvMarginPx = 0.05;
inline constexpr double kZMarginM = 1e-3;

inline PerceptionScene MakePerceptionScene(std::uint64_t seed, const PerceptionSceneSpec& spec) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto U = [&](double lo, double hi) { return lo + (hi - lo) * u(rng); };
  PerceptionScene s;
  s.camera.exposure_s = spec.exposure_s;
  if (spec.lever_arm) {
    s.camera.t_BC = core::Vec3(0.12, -0.04, 0.05);
    s.camera.R_BC = Eigen::AngleAxisd(0.3, core::Vec3::UnitY()).toRotationMatrix() * core::ForwardCameraRotation();
  }
  const core::Vec3 p0 = spec.world_offset + core::Vec3(U(-0.5, 0.5), U(-0.5, 0.5), 1.5 + U(-0.3, 0.3));
  // A goal 2.5–8 m ahead: near goals make some candidates enter the yaw-hold radius.
  s.goal = p0 + core::Vec3(U(2.5, 8.0), U(-0.5, 0.5), 0.0);
  s.batch.Reset(s.goal);
  const core::Vec3 v0(U(0.0, 2.0), U(-0.5, 0.5), U(-0.3, 0.3));
  const core::Vec3 a0(U(-1.0, 1.0), U(-1.0, 1.0), U(-0.5, 0.5));
  for (int i = 0; i < spec.candidates; ++i) {
    const core::Vec3 pf = p0 + core::Vec3(U(1.5, 4.0), U(-1.5, 1.5), U(-0.7, 0.7));
    s.batch.Add(p0, v0, a0, pf, U(spec.T_min, spec.T_max), U(-0.2, 0.2), static_cast<std::uint64_t>(i));
  }
  // Draw features until there are enough, dropping those close to a visibility boundary at
  // any reference pose.
  std::vector<std::vector<kernels::PoseSample>> poses;
  for (int i = 0; i < s.batch.size(); ++i)
    poses.push_back(kernels::SamplePoses(s.batch.trajectory(i), s.batch.yaw_profile(i), s.perception.sample_dt));
  const core::Camera& cam = s.camera;
  while (static_cast<int>(s.features.size()) < spec.features) {
    const core::Vec3 P = p0 + core::Vec3(U(0.3, 16.0), U(-7.0, 7.0), U(-3.0, 4.0));
    bool near = false;
    for (const auto& ps : poses) {
      for (const auto& pose : ps) {
        const core::Vec3 Pc = kernels::FeatureInCamera(pose, cam, P);
        if (std::fabs(Pc.z() - cam.z_min) < kZMarginM || std::fabs(Pc.z() - cam.z_max) < kZMarginM) near = true;
        if (Pc.z() > cam.z_min) {
          const core::Vec2 uv = cam.Project(Pc);
          for (double e : {uv.x(), uv.x() - cam.width, uv.y(), uv.y() - cam.height})
            if (std::fabs(e) < kUvMarginPx) near = true;
        }
        if (near) break;
      }
      if (near) break;
    }
    if (near) {
      ++s.dropped;
    } else {
      s.features.push_back(P);
    }
  }
  return s;
}

}  // namespace paplan::testing
