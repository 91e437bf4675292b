#include "testing/rappids_scenes.h"

#include <cmath>

#include "paplan/core/pyramid_builder.h"

namespace paplan::testing {

core::DepthPolicy RappidsPolicy() {
  core::DepthPolicy p;
  p.invalid = core::InvalidDepthPolicy::kMaxRange;
  return p;
}

core::Camera RappidsCamera(const RappidsSceneSpec& spec) {
  core::Camera c;
  c.fx = c.fy = spec.f;
  c.cx = spec.cx;
  c.cy = spec.cy;
  c.width = spec.width;
  c.height = spec.height;
  c.R_BC = core::Mat3::Identity();
  c.t_BC = core::Vec3::Zero();
  return c;
}

RappidsSceneGenerator::RappidsSceneGenerator(std::uint64_t seed, const RappidsSceneSpec& spec)
    : spec_(spec), rng_(seed) {}

double RappidsSceneGenerator::Uniform(double lo, double hi) {
  return lo + (hi - lo) * (static_cast<double>(rng_() >> 11) * 0x1.0p-53);
}

RappidsScene RappidsSceneGenerator::Next() {
  const RappidsSceneSpec& s = spec_;
  RappidsScene scene;
  scene.width = s.width;
  scene.height = s.height;
  scene.depth_scale = s.depth_scale;
  scene.raw.assign(static_cast<std::size_t>(s.width) * s.height, 0xFFFF);
  for (int k = 0; k < s.obstacles; ++k) {
    // As RAPPIDS: an integer centre column, the row on the image diagonal, then depth, angle, width.
    const int centre_x = std::min(s.width - 1, static_cast<int>(Uniform(0.0, s.width)));
    const int centre_y = static_cast<int>(static_cast<float>(s.height) / static_cast<float>(s.width) * centre_x);
    const double depth = Uniform(s.obstacle_depth_min, s.obstacle_depth_max);
    const auto value = static_cast<std::uint16_t>(depth / s.depth_scale);
    const double angle = Uniform(0.0, 180.0) * (3.14159265358979323846 / 180.0);
    const double thickness = s.f * Uniform(s.obstacle_width_min, s.obstacle_width_max) / depth;
    // An infinitely long bar along (cos θ, sin θ): pixel centres within thickness/2 of its axis.
    const double nx = -std::sin(angle), ny = std::cos(angle);
    for (int v = 0; v < s.height; ++v)
      for (int u = 0; u < s.width; ++u)
        if (std::fabs((u - centre_x) * nx + (v - centre_y) * ny) <= 0.5 * thickness)
          scene.raw[static_cast<std::size_t>(v) * s.width + u] = value;
  }
  scene.camera = RappidsCamera(s);
  scene.state.p = core::Vec3::Zero();
  scene.state.v = core::Vec3(Uniform(-s.v_xy, s.v_xy), Uniform(-s.v_xy, s.v_xy), Uniform(s.vz_min, s.vz_max));
  scene.state.a = core::Vec3(0.0, -Uniform(-s.a_y, s.a_y), 0.0);
  scene.state.R_WB = core::Mat3::Identity();
  return scene;
}

core::DepthImage RappidsScene::Depth(const core::DepthPolicy& policy) const {
  std::vector<float> metres(raw.size());
  for (std::size_t i = 0; i < raw.size(); ++i)
    metres[i] = (raw[i] == 0 || raw[i] == 0xFFFF) ? 0.0f : static_cast<float>(raw[i] * depth_scale);
  return core::DepthImage::FromMetres(width, height, metres, policy);
}

std::vector<core::Trajectory> RappidsScene::Candidates(int n, std::uint64_t seed,
                                                       const core::SamplingRange& range) const {
  core::CandidateSampler sampler(camera, state, range, seed);
  std::vector<core::Trajectory> out;
  out.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) out.push_back(sampler.Build(sampler.Next()));
  return out;
}

std::vector<core::Trajectory> RappidsScene::WindowCandidates(int n, std::uint64_t seed, double r, double l) const {
  core::PyramidParams params;
  params.radius = r;
  params.min_check_depth = l;
  const core::PyramidBuilder window(Depth(RappidsPolicy()), camera, params);
  std::mt19937_64 rng(seed);
  auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * (static_cast<double>(rng() >> 11) * 0x1.0p-53); };
  std::vector<core::Trajectory> out;
  out.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double u = uniform(window.window_x0() - 0.5, window.window_x1() + 0.5);
    const double v = uniform(window.window_y0() - 0.5, window.window_y1() + 0.5);
    const core::Vec3 pf = camera.Deproject(u, v, uniform(1.5, 3.0));
    out.push_back(core::Trajectory::MinJerk(state.p, state.v, state.a, pf, uniform(2.0, 3.0)));
  }
  return out;
}

}  // namespace paplan::testing
