// Seeded RAPPIDS-style candidate sampling (SPEC §2).
//
// Each draw picks a pixel uniformly in the image less an edge margin, a depth uniformly in
// [depth_min, depth_max] (along the optical axis) and deprojects it: pf_C. In the world,
// pf_W = t_WB + R_WB (t_BC + R_BC pf_C). The duration is uniform in [T_min, T_max].
// Random numbers come from std::mt19937_64; the mapping to doubles is our own (53-bit
// mantissa), not std::uniform_real_distribution, so a seed reproduces a batch bit-for-bit on
// every standard library.
//
// Two options for flight (docs/scheduler.md, "Sampling that does not dive"); both off by
// default, which is SPEC §2 exactly:
// - attitude = kLevel deprojects with the body's roll and pitch removed: R_WB is replaced by
//   the rotation about z_W by the heading of the body's x-axis, atan2(R_WB(1,0), R_WB(0,0)).
//   A body pitched down by its acceleration then does not pull the end points down with it.
//   pf_C is the end point in that level camera's frame.
// - altitude_band > 0 keeps the end points' height within the band around band_center_z (the
//   goal's height): a draw outside it is drawn again (pixel, depth and T), up to
//   kMaxBandDraws draws, the last of which is kept whatever its height (the checks that follow
//   treat it like any other).
#pragma once

#include <cstdint>
#include <random>
#include <string_view>

#include "paplan/core/camera.h"
#include "paplan/core/trajectory.h"

namespace paplan::core {

enum class SamplingAttitude : std::uint8_t {
  kBody = 0,   // "body": the camera at the body's attitude (SPEC §2)
  kLevel = 1,  // "level": the body's heading only, roll and pitch removed
};
const char* ToString(SamplingAttitude attitude);
// "body" or "level"; false for any other name.
bool ParseSamplingAttitude(std::string_view name, SamplingAttitude* attitude);

inline constexpr int kMaxBandDraws = 32;

struct SamplingRange {
  double depth_min = 1.5, depth_max = 4.0;  // m
  double T_min = 1.0, T_max = 4.0;          // s
  double edge_margin_px = 4.0;              // px kept clear at each image border
  SamplingAttitude attitude = SamplingAttitude::kBody;
  double altitude_band = 0.0;               // m, half-width around the goal's height; 0: none
};

// The rotation about z_W by the heading of R's x-axis (R with its roll and pitch removed).
Mat3 LevelRotation(const Mat3& R);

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
  // band_center_z: the height the altitude band is centred on (the goal's), m.
  CandidateSampler(const Camera& camera, const VehicleState& state, const SamplingRange& range,
                   std::uint64_t seed, double band_center_z = 0.0);

  CandidateSample Next();
  // The min-jerk trajectory from the state to a sample.
  Trajectory Build(const CandidateSample& s) const;

 private:
  double Uniform(double lo, double hi);  // [lo, hi)
  CandidateSample Draw();                // one draw of SPEC §2 at the sampling attitude
  Camera camera_;
  VehicleState state_;
  SamplingRange range_;
  double band_center_z_;
  Mat3 R_sample_;  // R_WB, or its level rotation
  std::mt19937_64 rng_;
};

}  // namespace paplan::core
