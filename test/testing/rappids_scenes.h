// The RAPPIDS benchmark scenes (Bucki et al. 2020, Section IV; their test/Benchmarker.cpp), for
// the collision tests and benchmarks.
//
// A scene is a 160×120 16-bit depth image in millimetres with f = 386.643/4 ≈ 96.66 px and the
// principal point at the centre. Its background is 65535, "no return": infinitely far, so use
// the `max_range` invalid-depth policy. Two obstacles 0.2 m wide are painted in turn (the later
// one over the earlier): infinitely long bars at a uniform angle in [0°, 180°), centred on the
// image diagonal, at a uniform depth in [1.5, 3] m and f·w/d pixels thick. The vehicle starts at
// the camera centre with v ∈ [−1, 1]² × [0, 4] m/s and a = (0, −a_y, 0), a_y ∈ [−5, 5] m/s²,
// all in the camera frame (x right, y down, z forward). RAPPIDS draws candidates with the end
// pixel uniform over the whole image, the depth in [1.5, 3] m and T in [2, 3] s.
//
// Everything is seeded (std::mt19937_64 with the 53-bit mapping of candidate_sampler.h), so a
// seed gives the same scenes on every platform. The scene's camera has R_BC = I and t_BC = 0,
// so the body, camera and world frames coincide and trajectories are in the camera frame.
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "paplan/core/camera.h"
#include "paplan/core/candidate_sampler.h"
#include "paplan/core/depth_image.h"
#include "paplan/core/trajectory.h"

namespace paplan::testing {

struct RappidsSceneSpec {
  int width = 160, height = 120;
  double f = 386.643 / 4.0;  // px
  double cx = 80.0, cy = 60.0;
  double depth_scale = 0.001;  // m per unit
  int obstacles = 2;
  double obstacle_width_min = 0.2, obstacle_width_max = 0.2;  // m
  double obstacle_depth_min = 1.5, obstacle_depth_max = 3.0;  // m
  double v_xy = 1.0, vz_min = 0.0, vz_max = 4.0;              // m/s
  double a_y = 5.0;                                           // m/s²
  core::SamplingRange candidates{1.5, 3.0, 2.0, 3.0, 0.0};    // RAPPIDS's RandomTrajectoryGenerator
};

struct RappidsScene {
  int width = 0, height = 0;
  std::vector<std::uint16_t> raw;  // row-major, units of depth_scale; 65535 = no return
  double depth_scale = 0.001;
  core::Camera camera;             // R_BC = I, t_BC = 0
  core::VehicleState state;        // p = 0, R_WB = I: the camera frame

  // The depth image with 0 and 65535 invalid, under the given policy.
  core::DepthImage Depth(const core::DepthPolicy& policy) const;
  // n candidates drawn as RAPPIDS does (spec.candidates), camera frame.
  std::vector<core::Trajectory> Candidates(int n, std::uint64_t seed, const core::SamplingRange& range) const;
  // n candidates whose end points (depth 1.5–3 m, T 2–3 s) lie in the field-of-view window
  // that the planning radius r leaves free at min_check_depth l (pyramid_builder.h): there
  // the pyramids can accept, so far more of them need the exact check.
  std::vector<core::Trajectory> WindowCandidates(int n, std::uint64_t seed, double r = 0.46, double l = 1.0) const;
};

// The benchmark camera: 160×120, f = 96.66, principal point at the centre, R_BC = I, t_BC = 0.
core::Camera RappidsCamera(const RappidsSceneSpec& spec = {});

class RappidsSceneGenerator {
 public:
  explicit RappidsSceneGenerator(std::uint64_t seed, const RappidsSceneSpec& spec = {});
  RappidsScene Next();
  const RappidsSceneSpec& spec() const { return spec_; }

 private:
  double Uniform(double lo, double hi);  // [lo, hi)
  RappidsSceneSpec spec_;
  std::mt19937_64 rng_;
};

// The max_range policy that RAPPIDS scenes need (SPEC §5), with the other defaults.
core::DepthPolicy RappidsPolicy();

}  // namespace paplan::testing
