#include "paplan/kernels/depth_mesh.h"

#include <tbb/task_group.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "paplan/core/bezier.h"
#include "paplan/core/geometry.h"
#include "paplan/kernels/embree_device.h"

namespace paplan::kernels {

using core::Vec3;

namespace {

RTCGeometry NewTriangles(RTCDevice device, std::vector<float>& vertex, std::vector<unsigned>& index) {
  RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  // Embree reads the last vertex with a 16-byte load: the vector carries one float of padding.
  rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, vertex.data(), 0, 3 * sizeof(float),
                             (vertex.size() - 1) / 3);
  rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, index.data(), 0, 3 * sizeof(unsigned),
                             index.size() / 3);
  rtcCommitGeometry(g);
  return g;
}

}  // namespace

double VerificationTolerance(double depth, const core::Camera& camera) {
  return std::max(0.01, depth / std::min(camera.fx, camera.fy));
}

struct DepthMeshAccess {
  struct Query {
    const DepthMesh* mesh;
    Vec3 p;
    double best2;
    bool any;  // stop at the first triangle within the radius
  };

  static bool Callback(RTCPointQueryFunctionArguments* args) {
    auto* q = static_cast<Query*>(args->userPtr);
    const DepthMesh& m = *q->mesh;
    const bool is_mesh = args->geomID == m.mesh_geom_;
    const float* V = is_mesh ? m.mesh_vertex_.data() : m.wall_vertex_.data();
    const unsigned* I = (is_mesh ? m.mesh_index_.data() : m.wall_index_.data()) + 3 * std::size_t{args->primID};
    auto vertex = [&](unsigned i) { return Vec3(V[3 * i], V[3 * i + 1], V[3 * i + 2]); };
    const double d2 = core::PointTriangleDistance2(q->p, vertex(I[0]), vertex(I[1]), vertex(I[2]));
    if (!(d2 < q->best2)) return false;
    q->best2 = d2;
    if (q->any) {
      args->query->radius = 0.0f;  // found one: end the traversal
      return true;
    }
    // Shrink the search sphere (never grow it: Embree forbids that), with a little slack so
    // that float rounding cannot cull a triangle that is closer in double precision.
    const float r = static_cast<float>(std::sqrt(d2) * (1.0 + 1e-6) + 1e-7);
    args->query->radius = std::min(args->query->radius, r);
    return true;
  }
};

core::Expected<std::unique_ptr<DepthMesh>> DepthMesh::Build(const core::DepthImage& depth, const core::Camera& camera,
                                                            const DepthMeshParams& params) {
  if (depth.empty()) return core::Status::InvalidArgument("depth: the image is empty");
  if (depth.width() != camera.width || depth.height() != camera.height)
    return core::Status::InvalidArgument("camera.width/height: " + std::to_string(camera.width) + "x" +
                                         std::to_string(camera.height) + " does not match the depth image " +
                                         std::to_string(depth.width()) + "x" + std::to_string(depth.height()));
  std::unique_ptr<DepthMesh> m(new DepthMesh());
  m->camera_ = camera;
  m->params_ = params;
  const int W = depth.width(), H = depth.height();

  // Vertices: the deprojected centre of every pixel with a finite depth.
  std::vector<int> vid(static_cast<std::size_t>(W) * H, -1);
  double max_depth = params.min_check_depth;
  int nv = 0;
  m->mesh_vertex_.reserve(static_cast<std::size_t>(W) * H * 3 + 1);
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const float d = depth.at(u, v);
      if (!std::isfinite(d)) continue;
      const Vec3 p = camera.Deproject(u, v, d);
      m->mesh_vertex_.insert(m->mesh_vertex_.end(), {static_cast<float>(p.x()), static_cast<float>(p.y()),
                                                     static_cast<float>(p.z())});
      vid[static_cast<std::size_t>(v) * W + u] = nv++;
      max_depth = std::max(max_depth, static_cast<double>(d));
    }
  }
  m->mesh_vertex_.push_back(0.0f);
  // Triangles: two per 2×2 block of meshed pixels, or the one spanned by three of them.
  for (int v = 0; v + 1 < H; ++v) {
    for (int u = 0; u + 1 < W; ++u) {
      const int a = vid[static_cast<std::size_t>(v) * W + u], b = vid[static_cast<std::size_t>(v) * W + u + 1];
      const int c = vid[static_cast<std::size_t>(v + 1) * W + u], d = vid[static_cast<std::size_t>(v + 1) * W + u + 1];
      const int valid = (a >= 0) + (b >= 0) + (c >= 0) + (d >= 0);
      auto tri = [&](int i, int j, int k) {
        m->mesh_index_.insert(m->mesh_index_.end(), {static_cast<unsigned>(i), static_cast<unsigned>(j),
                                                     static_cast<unsigned>(k)});
      };
      if (valid == 4) {
        tri(a, b, c);
        tri(b, d, c);
      } else if (valid == 3) {
        if (a < 0) tri(b, d, c);
        else if (b < 0) tri(a, d, c);
        else if (c < 0) tri(a, b, d);
        else tri(a, b, c);
      }
    }
  }

  // The walls: frustum side planes through the outer pixel edges, from l to far.
  const double l = params.min_check_depth;
  m->far_depth_ = 2.0 * max_depth + 10.0;
  const double us[4] = {-0.5, W - 0.5, W - 0.5, -0.5}, vs[4] = {-0.5, -0.5, H - 0.5, H - 0.5};
  for (double z : {l, m->far_depth_}) {
    for (int i = 0; i < 4; ++i) {
      const Vec3 p = camera.Deproject(us[i], vs[i], z);
      m->wall_vertex_.insert(m->wall_vertex_.end(), {static_cast<float>(p.x()), static_cast<float>(p.y()),
                                                     static_cast<float>(p.z())});
    }
  }
  m->wall_vertex_.push_back(0.0f);
  for (unsigned i = 0; i < 4; ++i) {  // corners i, i+1 at depth l (0..3) and far (4..7)
    const unsigned j = (i + 1) % 4;
    m->wall_index_.insert(m->wall_index_.end(), {i, j, j + 4, i, j + 4, i + 4});
  }

  RTCDevice device = SharedEmbreeDevice();
  m->scene_ = rtcNewScene(device);
  rtcSetSceneFlags(m->scene_, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(m->scene_, params.quality);
  if (!m->mesh_index_.empty()) {
    RTCGeometry g = NewTriangles(device, m->mesh_vertex_, m->mesh_index_);
    m->mesh_geom_ = rtcAttachGeometry(m->scene_, g);
    rtcReleaseGeometry(g);
  }
  RTCGeometry walls = NewTriangles(device, m->wall_vertex_, m->wall_index_);
  m->wall_geom_ = rtcAttachGeometry(m->scene_, walls);
  rtcReleaseGeometry(walls);
  // An isolated context: cancelling a task group the caller runs in cannot reach this build.
  tbb::task_group_context isolated(tbb::task_group_context::isolated);
  tbb::task_group group(isolated);
  group.run_and_wait([&] { rtcCommitScene(m->scene_); });
  const RTCError err = rtcGetDeviceError(device);
  if (err != RTC_ERROR_NONE)
    return core::Status::Internal("embree: building the depth mesh failed (error " + std::to_string(err) + ")");
  return m;
}

DepthMesh::~DepthMesh() {
  if (scene_ != nullptr) rtcReleaseScene(scene_);
}

bool DepthMesh::InView(const Vec3& p) const {
  if (!(p.z() > 0.0)) return false;
  const core::Vec2 uv = camera_.Project(p);
  return uv.x() >= -0.5 && uv.x() <= camera_.width - 0.5 && uv.y() >= -0.5 && uv.y() <= camera_.height - 0.5;
}

bool DepthMesh::Occluded(const Vec3& p) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay ray;
  ray.org_x = ray.org_y = ray.org_z = 0.0f;
  ray.dir_x = static_cast<float>(p.x());
  ray.dir_y = static_cast<float>(p.y());
  ray.dir_z = static_cast<float>(p.z());
  ray.tnear = 0.0f;
  ray.tfar = 1.0f;
  ray.time = 0.0f;
  ray.mask = 0xFFFFFFFFu;
  ray.id = 0;
  ray.flags = 0;
  rtcOccluded1(scene_, &context, &ray);
  return ray.tfar < 0.0f;  // Embree sets tfar to −inf on a hit
}

double DepthMesh::NearestDistance(const Vec3& p, double radius) const { return Query(p, radius, false); }

bool DepthMesh::AnyWithin(const Vec3& p, double radius) const { return Query(p, radius, true) < radius; }

double DepthMesh::Query(const Vec3& p, double radius, bool any) const {
  RTCPointQuery query;
  query.x = static_cast<float>(p.x());
  query.y = static_cast<float>(p.y());
  query.z = static_cast<float>(p.z());
  query.time = 0.0f;
  query.radius = static_cast<float>(radius);
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  DepthMeshAccess::Query q{this, p, radius * radius, any};
  rtcPointQuery(scene_, &query, &context, &DepthMeshAccess::Callback, &q);
  return std::min(radius, std::sqrt(q.best2));
}

double DepthMesh::Clearance(const Vec3& p, double radius) const {
  // A hidden or out-of-view point fails whatever its distance; searching only within the radius
  // keeps that query as cheap as the others (the violation is then reported within [r, 2r]).
  if (!InView(p) || Occluded(p)) return -NearestDistance(p, radius);
  return NearestDistance(p, radius);
}

bool DepthMesh::IsFree(const Vec3& p, double radius) const {
  return InView(p) && !Occluded(p) && !AnyWithin(p, radius);
}

TrajectoryCheck DepthMesh::CheckTrajectory(const core::Trajectory& traj, double radius, double spacing,
                                           CheckMode mode) const {
  const double T = traj.duration();
  const double vmax = core::SpeedBound(traj);  // bezier.h
  const int n = std::max(1, static_cast<int>(std::ceil(vmax * T / spacing)));
  TrajectoryCheck out;
  for (int j = 0; j <= n; ++j) {
    const Vec3 p = traj.Position(T * j / n);
    if (p.z() < params_.min_check_depth) continue;
    ++out.samples;
    if (mode == CheckMode::kVerdict) {
      if (!IsFree(p, radius)) {
        out.free = false;
        out.max_violation_m = out.max_excess_m = std::numeric_limits<double>::quiet_NaN();
        return out;
      }
      continue;
    }
    const double violation = radius - Clearance(p, radius);
    out.free = out.free && violation <= 0.0;
    out.max_violation_m = std::max(out.max_violation_m, violation);
    out.max_excess_m = std::max(out.max_excess_m, violation - VerificationTolerance(p.z(), camera_));
  }
  if (mode == CheckMode::kVerdict) out.max_violation_m = out.max_excess_m = 0.0;
  return out;
}

}  // namespace paplan::kernels
