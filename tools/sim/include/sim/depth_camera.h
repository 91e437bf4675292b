// The simulated depth camera (docs/simulator.md, "Sensors"): Embree ray casting at the true
// camera pose, with range-dependent noise and invalid returns.
//
// Pixel (u, v) (integer column u, row v) is the ray through the pixel coordinates (u, v) of
// the pinhole model of SPEC §1, i.e. pixel centres sit on integer coordinates, exactly as
// core::Camera::Deproject(u, v, Z) reads them back. The value is the depth Z along the optical
// axis, not the ray length. Noise: Z + σ(Z) n with σ(Z) = noise_coeff_per_m · Z² (stereo
// depth error grows with the square of the range) and n standard normal. A pixel is invalid
// (0 in the metre image, 0 in the 16UC1 image) when the ray hits nothing, when the measured
// depth is outside [min_range_m, max_range_m], or at random with probability dropout_rate.
// All noise of a frame comes from one seed through a counter per pixel, so a frame is
// bit-identical whatever the number of threads.
// A stereo sensor (stereo_baseline_m = b > 0; the `d435` model) also loses, as a real active
// stereo camera does: (1) the stereo shadow, the pixels whose surface point the second imager,
// at t_WC + b x_C, cannot see (Embree occlusion test); (2) the pixels at depth discontinuities,
// where the matching window straddles two disparities: a pixel is invalid when any pixel within
// edge_hole_px (Chebyshev distance) differs from it in disparity f_x b / Z by more than
// edge_disparity_px (a pixel with no hit has disparity 0). The disparity test leaves smooth
// surfaces whole (adjacent rows of a floor 1.2 m below the camera differ by 0.04 px) and cuts a
// 1–2 px band round a box 2 m in front of a wall at 4 m (1.2 px jump).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "paplan/core/config.h"
#include "paplan/core/camera.h"
#include "paplan/core/depth_image.h"
#include "sim/world.h"

namespace cv {
class Mat;
}

namespace paplan::sim {

// The SPEC §10 planning camera: 160×120, f = 96.66 px, mounted forward (SPEC §1).
core::Camera DefaultDepthCamera();

struct DepthCameraOptions {
  std::string model = "default";  // the DepthSensorModel these options came from (for reports)
  core::Camera camera = DefaultDepthCamera();  // intrinsics and mount (exposure/σ_n unused)
  double rate_hz = core::kFrameRateHz;  // SPEC §10
  double min_range_m = 0.3;
  double max_range_m = 20.0;
  double noise_coeff_per_m = 0.005;  // σ(Z) = k Z²: 8 cm at 4 m, about a D455
  double dropout_rate = 0.01;        // fraction of pixels lost at random
  double stereo_baseline_m = 0.0;    // > 0: stereo shadow and discontinuity holes (see above)
  double edge_disparity_px = 0.5;    // disparity jump that makes a hole (with a baseline)
  int edge_hole_px = 1;              // how far from a jump the holes reach, px

  Status Validate() const;
};

// The named depth sensors of `paplan sim --depth-sensor` (docs/simulator.md, "Sensors"), each
// with the SPEC §10 planning camera:
//   "default": σ = 0.005 Z² m, 1 % random drop-outs, range [0.3, 20] m, no holes at edges
//              (what the simulator has always used);
//   "ideal":   exact depth, no drop-outs, range [0.3, 20] m;
//   "d435":    D435-like active stereo: σ = 0.005 Z² m, 1 % drop-outs, range [0.3, 20] m, and
//              a 50 mm baseline: the stereo shadow and holes at depth discontinuities.
// InvalidArgument naming the list for any other name.
Expected<DepthCameraOptions> DepthSensorModel(const std::string& name);
const std::vector<std::string>& DepthSensorModelNames();

// One depth frame in metres; 0 marks an invalid pixel. Row-major, pixel (u, v) at v·width + u.
struct DepthFrame {
  int width = 0, height = 0;
  std::vector<float> metres;

  float at(int u, int v) const { return metres[static_cast<std::size_t>(v) * width + u]; }
  // The core image with the SPEC §5 invalid-pixel policy applied.
  core::DepthImage ToDepthImage(const core::DepthPolicy& policy) const;
  // 16UC1 in millimetres (0 invalid; depths above 65.534 m are invalid too).
  cv::Mat ToMillimetres() const;
};

// Renders the world from the camera at R_WC (camera → world) and camera centre t_WC.
DepthFrame RenderDepth(const World& world, const DepthCameraOptions& options, const Mat3& R_WC, const Vec3& t_WC,
                       std::uint64_t noise_seed);

}  // namespace paplan::sim
