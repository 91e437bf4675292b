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
  return Status::Ok();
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
  f.metres.assign(static_cast<std::size_t>(cam.width) * cam.height, 0.0f);
  if (!world.built()) return f;
  tbb::parallel_for(tbb::blocked_range<int>(0, cam.height), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v < rows.end(); ++v) {
      for (int u = 0; u < cam.width; ++u) {
        // Direction with unit z in the camera frame: the hit distance t is the depth Z.
        const Vec3 d = R_WC * Vec3((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
        double z;
        if (!world.Intersect(t_WC, d, &z)) continue;
        const std::size_t i = static_cast<std::size_t>(v) * cam.width + u;
        const std::uint64_t key = DeriveSeed(noise_seed, i);
        if (HashUniform(key, 0) < o.dropout_rate) continue;
        const double n = NormalFromUniforms(HashUniform(key, 1), HashUniform(key, 2));
        const double measured = z + o.noise_coeff_per_m * z * z * n;
        if (measured < o.min_range_m || measured > o.max_range_m) continue;
        f.metres[i] = static_cast<float>(measured);
      }
    }
  });
  return f;
}

}  // namespace paplan::sim
