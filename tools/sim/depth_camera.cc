#include "sim/depth_camera.h"

#include <cmath>
#include <limits>
#include <opencv2/core.hpp>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "sim/random.h"

namespace paplan::sim {

core::Camera DefaultDepthCamera() {
  core::Camera c;
  c.width = 160;
  c.height = 120;
  c.fx = c.fy = 96.66;
  c.cx = 80.0;
  c.cy = 60.0;
  return c;
}

Status DepthCameraOptions::Validate() const {
  Status s = camera.Validate("depth_camera");
  if (!s.ok()) return s;
  if (!(rate_hz > 0.0)) return Status::InvalidArgument("depth_camera.rate_hz: must be > 0");
  if (!(min_range_m >= 0.0 && max_range_m > min_range_m))
    return Status::InvalidArgument("depth_camera.max_range_m: must exceed min_range_m >= 0");
  if (!(noise_coeff_per_m >= 0.0)) return Status::InvalidArgument("depth_camera.noise_coeff_per_m: must be >= 0");
  if (!(dropout_rate >= 0.0 && dropout_rate <= 1.0))
    return Status::InvalidArgument("depth_camera.dropout_rate: must be in [0, 1]");
  if (!(stereo_baseline_m >= 0.0 && std::isfinite(stereo_baseline_m)))
    return Status::InvalidArgument("depth_camera.stereo_baseline_m: must be finite and >= 0");
  if (!(edge_disparity_px > 0.0)) return Status::InvalidArgument("depth_camera.edge_disparity_px: must be > 0");
  if (edge_hole_px < 0 || edge_hole_px > 16) return Status::InvalidArgument("depth_camera.edge_hole_px: must be in [0, 16]");
  return Status::Ok();
}

const std::vector<std::string>& DepthSensorModelNames() {
  static const std::vector<std::string> kNames = {"default", "ideal", "d435"};
  return kNames;
}

Expected<DepthCameraOptions> DepthSensorModel(const std::string& name) {
  DepthCameraOptions o;
  o.model = name;
  if (name == "default") return o;
  if (name == "ideal") {
    o.noise_coeff_per_m = 0.0;
    o.dropout_rate = 0.0;
    return o;
  }
  if (name == "d435") {
    o.noise_coeff_per_m = 0.005;
    o.dropout_rate = 0.01;
    o.stereo_baseline_m = 0.050;
    o.edge_disparity_px = 0.5;
    o.edge_hole_px = 1;
    return o;
  }
  std::string list;
  for (const std::string& n : DepthSensorModelNames()) list += (list.empty() ? "" : "|") + n;
  return Status::InvalidArgument("depth sensor: expected " + list + ", got \"" + name + "\"");
}

core::DepthImage DepthFrame::ToDepthImage(const core::DepthPolicy& policy) const {
  return core::DepthImage::FromMetres(width, height, metres, policy);
}

cv::Mat DepthFrame::ToMillimetres() const {
  cv::Mat mm(height, width, CV_16UC1);
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      const double z_mm = std::round(1000.0 * at(u, v));
      mm.at<std::uint16_t>(v, u) = (z_mm > 0.0 && z_mm < 65535.0) ? static_cast<std::uint16_t>(z_mm) : 0;
    }
  return mm;
}

DepthFrame RenderDepth(const World& world, const DepthCameraOptions& o, const Mat3& R_WC, const Vec3& t_WC,
                       std::uint64_t noise_seed) {
  const core::Camera& cam = o.camera;
  DepthFrame f;
  f.width = cam.width;
  f.height = cam.height;
  const std::size_t n = static_cast<std::size_t>(cam.width) * cam.height;
  f.metres.assign(n, 0.0f);
  if (!world.built()) return f;
  const bool stereo = o.stereo_baseline_m > 0.0;
  // Pass 1: the true depth of every pixel (0: no hit) and, for a stereo sensor, whether the
  // second imager sees the point.
  std::vector<double> truth(n, 0.0);
  std::vector<unsigned char> shadow(stereo ? n : 0, 0);
  const Vec3 t_WR = t_WC + R_WC * Vec3(o.stereo_baseline_m, 0.0, 0.0);
  tbb::parallel_for(tbb::blocked_range<int>(0, cam.height), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v < rows.end(); ++v) {
      for (int u = 0; u < cam.width; ++u) {
        // Direction with unit z in the camera frame: the hit distance t is the depth Z.
        const Vec3 d = R_WC * Vec3((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
        double z;
        if (!world.Intersect(t_WC, d, &z)) continue;
        const std::size_t i = static_cast<std::size_t>(v) * cam.width + u;
        truth[i] = z;
        // 2 cm short of the surface, so that the surface itself does not occlude its point.
        if (stereo) shadow[i] = world.Occluded(t_WR, t_WC + z * d, 0.02) ? 1 : 0;
      }
    }
  });
  // Pass 2: holes, drop-outs and noise.
  const double fb = cam.fx * o.stereo_baseline_m;
  const int r = o.edge_hole_px;
  tbb::parallel_for(tbb::blocked_range<int>(0, cam.height), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v < rows.end(); ++v) {
      for (int u = 0; u < cam.width; ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * cam.width + u;
        const double z = truth[i];
        if (!(z > 0.0)) continue;
        if (stereo) {
          if (shadow[i]) continue;
          const double disparity = fb / z;
          bool edge = false;
          for (int dv = -r; dv <= r && !edge; ++dv)
            for (int du = -r; du <= r && !edge; ++du) {
              const int uu = u + du, vv = v + dv;
              if (uu < 0 || vv < 0 || uu >= cam.width || vv >= cam.height) continue;
              const double zj = truth[static_cast<std::size_t>(vv) * cam.width + uu];
              edge = std::abs(disparity - (zj > 0.0 ? fb / zj : 0.0)) > o.edge_disparity_px;
            }
          if (edge) continue;
        }
        const std::uint64_t key = DeriveSeed(noise_seed, i);
        if (HashUniform(key, 0) < o.dropout_rate) continue;
        const double noise = NormalFromUniforms(HashUniform(key, 1), HashUniform(key, 2));
        const double measured = z + o.noise_coeff_per_m * z * z * noise;
        if (measured < o.min_range_m || measured > o.max_range_m) continue;
        f.metres[i] = static_cast<float>(measured);
      }
    }
  });
  return f;
}

}  // namespace paplan::sim
