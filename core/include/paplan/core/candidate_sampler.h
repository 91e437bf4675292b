// Seeded RAPPIDS-style candidate sampling (SPEC §2).
//
// Each draw picks a pixel uniformly in the image less an edge margin, a depth uniformly in
// [depth_min, depth_max] (along the optical axis) and deprojects it: pf_C. In the world,
// pf_W = t_WB + R_WB (t_BC + R_BC pf_C). The duration is uniform in [T_min, T_max].
// Random numbers come from std::mt19937_64; the mapping to doubles is our own (53-bit
// mantissa), not std::uniform_real_distribution, so a seed reproduces a batch bit-for-bit on
// every standard library.
#pragma once

#include <cstdint>
#include <random>

#include "paplan/core/camera.h"
#include "paplan/core/trajectory.h"

namespace paplan::core {

struct SamplingRange {
  double depth_min = 1.5, depth_max = 4.0;  // m
  double T_min = 1.0, T_max = 4.0;          // s
  double edge_margin_px = 4.0;              // px kept clear at each image border
};

struct VehicleState {
  Vec3 p = Vec3::Zero(), v = Vec3::Zero(), a = Vec3::Zero();  // world
  Mat3 R_WB = Mat3::Identity();
};

struct CandidateSample {
  Vec3 pf_C;  // end point in the camera frame at the current pose
  Vec3 pf_W;  // end point in the world frame
  double T;
};

class CandidateSampler {
 public:
  CandidateSampler(const Camera& camera, const VehicleState& state, const SamplingRange& range,
                   std::uint64_t seed);

  CandidateSample Next();
  // The min-jerk trajectory from the state to a sample.
  Trajectory Build(const CandidateSample& s) const;

 private:
  double Uniform(double lo, double hi);  // [lo, hi)
  Camera camera_;
  VehicleState state_;
  SamplingRange range_;
  std::mt19937_64 rng_;
};

}  // namespace paplan::core
