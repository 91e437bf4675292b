#include "paplan/kernels/depth_mesh.h"

#include <tbb/task_group.h>

#include <functional>

#include <algorithm>
#include <mutex>
#include <cmath>
#include <limits>

#include "paplan/core/bezier.h"
#include "paplan/core/geometry.h"
#include "paplan/kernels/embree_device.h"

namespace paplan::kernels {

using core::Vec3;

namespace {

// Triangles (3 indices a primitive) or quads (4: Embree splits (v0, v1, v2, v3) into the
// triangles v0 v1 v3 and v2 v3 v1; a triangle is the quad v0 v1 v2 v2).
// primitives [first, first + count) of index.
RTCGeometry NewGeometry(RTCDevice device, RTCGeometryType type, std::vector<float>& vertex,
                        std::vector<unsigned>& index, std::size_t first, std::size_t count, RTCBuildQuality quality) {
  const bool quads = type == RTC_GEOMETRY_TYPE_QUAD;
  const std::size_t per = quads ? 4 : 3;
  RTCGeometry g = rtcNewGeometry(device, type);
  rtcSetGeometryBuildQuality(g, quality);
  // Embree reads the last vertex with a 16-byte load: the vector carries one float of padding.
  rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, vertex.data(), 0, 3 * sizeof(float),
                             (vertex.size() - 1) / 3);
  rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, quads ? RTC_FORMAT_UINT4 : RTC_FORMAT_UINT3, index.data(),
                             first * per * sizeof(unsigned), per * sizeof(unsigned), count);
  rtcCommitGeometry(g);
  return g;
}

// A new scene for geometry g (released here), or g's scene updated in place.
RTCScene SceneOf(RTCScene scene, RTCDevice device, RTCBuildQuality quality, const std::function<RTCGeometry()>& make,
                 bool update_index) {
  if (scene == nullptr) {
    scene = rtcNewScene(device);
    // DYNAMIC: the scene is rebuilt in place frame after frame (and LOW quality needs it).
    rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST | RTC_SCENE_FLAG_DYNAMIC);
    rtcSetSceneBuildQuality(scene, quality);
    RTCGeometry g = make();
    rtcAttachGeometry(scene, g);
    rtcReleaseGeometry(g);
  } else {
    RTCGeometry g = rtcGetGeometry(scene, 0);
    rtcUpdateGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0);
    if (update_index) rtcUpdateGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0);
    rtcCommitGeometry(g);
  }
  return scene;
}

// Commits the scene under an isolated context: cancelling a task group the caller runs in
// cannot reach this build.
core::Status Commit(RTCScene scene, RTCDevice device, const char* what) {
  tbb::task_group_context isolated(tbb::task_group_context::isolated);
  tbb::task_group group(isolated);
  group.run_and_wait([&] { rtcCommitScene(scene); });
  const RTCError err = rtcGetDeviceError(device);
  if (err != RTC_ERROR_NONE)
    return core::Status::Internal(std::string("embree: building ") + what + " failed (error " + std::to_string(err) + ")");
  return core::Status::Ok();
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
    bool any;               // stop at the first triangle within the radius
    const unsigned* quads;  // the queried tile's first quad; nullptr for the walls
  };

  static bool Callback(RTCPointQueryFunctionArguments* args) {
    auto* q = static_cast<Query*>(args->userPtr);
    const DepthMesh& m = *q->mesh;
    const bool is_mesh = q->quads != nullptr;
    const float* V = is_mesh ? m.mesh_vertex_.data() : m.wall_vertex_.data();
    auto vertex = [&](unsigned i) { return Vec3(V[3 * i], V[3 * i + 1], V[3 * i + 2]); };
    double d2;
    if (is_mesh) {  // a quad: the triangles v0 v1 v3 and v2 v3 v1 (v2 = v3 for a single triangle)
      const unsigned* I = q->quads + 4 * std::size_t{args->primID};
      const Vec3 v0 = vertex(I[0]), v1 = vertex(I[1]), v2 = vertex(I[2]), v3 = vertex(I[3]);
      d2 = core::PointTriangleDistance2(q->p, v0, v1, v3);
      if (I[2] != I[3]) d2 = std::min(d2, core::PointTriangleDistance2(q->p, v2, v3, v1));
    } else {
      const unsigned* I = m.wall_index_.data() + 3 * std::size_t{args->primID};
      d2 = core::PointTriangleDistance2(q->p, vertex(I[0]), vertex(I[1]), vertex(I[2]));
    }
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

core::Status DepthMesh::CheckInput(const core::DepthImage& depth, const core::Camera& camera) {
  if (depth.empty()) return core::Status::InvalidArgument("depth: the image is empty");
  if (depth.width() != camera.width || depth.height() != camera.height)
    return core::Status::InvalidArgument("camera.width/height: " + std::to_string(camera.width) + "x" +
                                         std::to_string(camera.height) + " does not match the depth image " +
                                         std::to_string(depth.width()) + "x" + std::to_string(depth.height()));
  return core::Status::Ok();
}

core::Expected<std::unique_ptr<DepthMesh>> DepthMesh::Build(const core::DepthImage& depth, const core::Camera& camera,
                                                            const DepthMeshParams& params) {
  if (const core::Status s = CheckInput(depth, camera); !s.ok()) return s;
  std::unique_ptr<DepthMesh> m(new DepthMesh());
  m->camera_ = camera;
  m->params_ = params;
  if (const core::Status s = m->Fill(depth); !s.ok()) return s;
  return m;
}

bool DepthMesh::Reusable(const core::Camera& camera, const DepthMeshParams& params) const {
  return wall_scene_ != nullptr && camera.width == camera_.width && camera.height == camera_.height &&
         params.min_check_depth == params_.min_check_depth && params.quality == params_.quality &&
         params.max_depth == params_.max_depth && params.tile_blocks == params_.tile_blocks;
}

void DepthMesh::LayOutTiles(int W, int H) {
  blocks_u_ = std::max(W - 1, 0);
  blocks_v_ = std::max(H - 1, 0);
  tile_side_ = params_.tile_blocks > 0 ? params_.tile_blocks : std::max({blocks_u_, blocks_v_, 1});
  tiles_u_ = (blocks_u_ + tile_side_ - 1) / tile_side_;
  const int tiles_v = (blocks_v_ + tile_side_ - 1) / tile_side_;
  tiles_.resize(static_cast<std::size_t>(tiles_u_) * tiles_v);
  std::size_t first = 0;
  for (int ty = 0; ty < tiles_v; ++ty)
    for (int tx = 0; tx < tiles_u_; ++tx) {
      Tile& t = tiles_[static_cast<std::size_t>(ty) * tiles_u_ + tx];
      t.u0 = tx * tile_side_;
      t.u1 = std::min(blocks_u_, t.u0 + tile_side_);
      t.v0 = ty * tile_side_;
      t.v1 = std::min(blocks_v_, t.v0 + tile_side_);
      t.first = first;
      t.count = static_cast<std::size_t>(t.u1 - t.u0) * (t.v1 - t.v0);
      first += t.count;
    }
}

int DepthMesh::tiles_built() const { return tiles_built_.load(); }

core::Status DepthMesh::BuildTile(Tile* tile) const {
  if (tile->count == 0 || !(tile->z_min <= tile->z_max)) return core::Status::Ok();  // no triangle: no scene
  RTCDevice device = SharedEmbreeDevice();
  auto* self = const_cast<DepthMesh*>(this);  // the shared buffers are only read
  tile->scene = SceneOf(tile->scene, device, params_.quality, [&] {
    return NewGeometry(device, RTC_GEOMETRY_TYPE_QUAD, self->mesh_vertex_, self->mesh_index_, tile->first, tile->count,
                       params_.quality);
  }, true);
  return Commit(tile->scene, device, "the depth mesh");
}

bool DepthMesh::EnsureTile(int t) const {
  Tile& tile = tiles_[static_cast<std::size_t>(t)];
  std::call_once(tile_once_[static_cast<std::size_t>(t)], [&] {
    tile.ok = BuildTile(&tile).ok();
    tiles_built_.fetch_add(1);
  });
  return tile.ok;
}

template <typename F>
bool DepthMesh::ForTilesIn(double u0, double u1, double v0, double v1, F f) const {
  if (tiles_.empty() || blocks_u_ == 0 || blocks_v_ == 0) return true;
  // Block i spans pixels [i, i + 1]; one more block each side for rounding.
  auto range = [](double lo, double hi, int blocks, int* b0, int* b1) {
    if (!(lo <= hi)) {  // NaN: everything
      lo = -1e9;
      hi = 1e9;
    }
    lo = std::max(lo, -4.0);
    hi = std::min(hi, static_cast<double>(blocks) + 4.0);
    *b0 = std::max(0, static_cast<int>(std::floor(lo)) - 2);
    *b1 = std::min(blocks - 1, static_cast<int>(std::floor(hi)) + 1);
  };
  int bu0, bu1, bv0, bv1;
  range(u0, u1, blocks_u_, &bu0, &bu1);
  range(v0, v1, blocks_v_, &bv0, &bv1);
  for (int ty = bv0 / tile_side_; bv0 <= bv1 && ty <= bv1 / tile_side_; ++ty)
    for (int tx = bu0 / tile_side_; bu0 <= bu1 && tx <= bu1 / tile_side_; ++tx)
      if (!f(ty * tiles_u_ + tx)) return false;
  return true;
}

core::Status DepthMesh::Rebuild(const core::DepthImage& depth, const core::Camera& camera) {
  if (const core::Status s = CheckInput(depth, camera); !s.ok()) return s;
  if (!Reusable(camera, params_)) return core::Status::InvalidArgument("depth mesh: rebuild needs the same image size");
  camera_ = camera;
  return Fill(depth);
}

// Fixed topology: one vertex per pixel (NaN where the depth is not finite) plus a NaN vertex,
// and two triangle slots per 2×2 block; a slot with no triangle points at the NaN vertex, which
// Embree leaves out of the BVH. So every image of a size has the same buffers, and a rebuild
// updates them in place: Embree then reuses its BVH memory (3× faster at 640×480).
core::Status DepthMesh::Fill(const core::DepthImage& depth) {
  const int W = depth.width(), H = depth.height();
  const core::Camera& camera = camera_;
  const float kNaN = std::numeric_limits<float>::quiet_NaN();
  const auto nan_vertex = static_cast<unsigned>(W * H);
  // Embree reads the last vertex with a 16-byte load: one float of padding after the NaN vertex.
  mesh_vertex_.resize(3 * (static_cast<std::size_t>(W) * H + 1) + 1);
  mesh_index_.resize(4 * static_cast<std::size_t>(std::max(W - 1, 0)) * std::max(H - 1, 0));
  if (tiles_.empty()) LayOutTiles(W, H);
  double max_depth = params_.min_check_depth;
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      float* out = &mesh_vertex_[3 * (static_cast<std::size_t>(v) * W + u)];
      const float d = depth.at(u, v);
      if (!std::isfinite(d)) {
        out[0] = out[1] = out[2] = kNaN;
        continue;
      }
      const Vec3 p = camera.Deproject(u, v, d);
      out[0] = static_cast<float>(p.x());
      out[1] = static_cast<float>(p.y());
      out[2] = static_cast<float>(p.z());
      max_depth = std::max(max_depth, static_cast<double>(d));
    }
  }
  float* nan_out = &mesh_vertex_[3 * static_cast<std::size_t>(nan_vertex)];
  nan_out[0] = nan_out[1] = nan_out[2] = kNaN;
  mesh_vertex_.back() = 0.0f;
  // One quad slot per 2×2 block: the block's two triangles (a b c and b d c, as the quad
  // a b d c), the one spanned by three meshed pixels (as x y z z), or nothing (the NaN vertex).
  triangles_ = 0;
  unsigned* slot = mesh_index_.data();
  const float cap = static_cast<float>(std::min(params_.max_depth, 1e30));
  auto deep = [&](unsigned id) { return mesh_vertex_[3 * static_cast<std::size_t>(id) + 2] > cap; };
  float z_lo = 0.0f, z_hi = 0.0f;  // the current tile's depth range
  auto z_of = [&](unsigned id) { return mesh_vertex_[3 * static_cast<std::size_t>(id) + 2]; };
  auto quad = [&](unsigned i, unsigned j, unsigned k, unsigned l, int tris) {
    if (tris > 0 && deep(i) && deep(j) && deep(k) && deep(l)) tris = 0;
    if (tris == 0) i = j = k = l = nan_vertex;
    if (tris > 0)
      for (const unsigned id : {i, j, k, l}) {
        z_lo = std::min(z_lo, z_of(id));
        z_hi = std::max(z_hi, z_of(id));
      }
    slot[0] = i;
    slot[1] = j;
    slot[2] = k;
    slot[3] = l;
    slot += 4;
    triangles_ += tris;
  };
  auto valid = [&](unsigned id) { return !std::isnan(mesh_vertex_[3 * static_cast<std::size_t>(id) + 2]); };
  // Tile by tile, so that each tile's quads are one range of the buffer.
  for (Tile& tile : tiles_) {
    z_lo = std::numeric_limits<float>::infinity();
    z_hi = -std::numeric_limits<float>::infinity();
    for (int v = tile.v0; v < tile.v1; ++v) {
      for (int u = tile.u0; u < tile.u1; ++u) {
        const auto a = static_cast<unsigned>(v * W + u), b = a + 1, c = a + static_cast<unsigned>(W), d = c + 1;
        const bool va = valid(a), vb = valid(b), vc = valid(c), vd = valid(d);
        const int n = va + vb + vc + vd;
        if (n == 4) quad(a, b, d, c, 2);
        else if (n < 3) quad(nan_vertex, nan_vertex, nan_vertex, nan_vertex, 0);
        else if (!va) quad(b, d, c, c, 1);
        else if (!vb) quad(a, d, c, c, 1);
        else if (!vc) quad(a, b, d, d, 1);
        else quad(a, b, c, c, 1);
      }
    }
    tile.z_min = z_lo;
    tile.z_max = z_hi;
  }

  // The walls: frustum side planes through the outer pixel edges, from l to far.
  const double l = params_.min_check_depth;
  far_depth_ = 2.0 * max_depth + 10.0;
  const double us[4] = {-0.5, W - 0.5, W - 0.5, -0.5}, vs[4] = {-0.5, -0.5, H - 0.5, H - 0.5};
  wall_vertex_.clear();
  for (double z : {l, far_depth_}) {
    for (int k = 0; k < 4; ++k) {
      const Vec3 p = camera.Deproject(us[k], vs[k], z);
      wall_vertex_.insert(wall_vertex_.end(), {static_cast<float>(p.x()), static_cast<float>(p.y()),
                                               static_cast<float>(p.z())});
    }
  }
  wall_vertex_.push_back(0.0f);
  if (wall_index_.empty()) {
    for (unsigned k = 0; k < 4; ++k) {  // corners k, k+1 at depth l (0..3) and far (4..7)
      const unsigned j = (k + 1) % 4;
      wall_index_.insert(wall_index_.end(), {k, j, j + 4, k, j + 4, k + 4});
    }
  }

  RTCDevice device = SharedEmbreeDevice();
  wall_scene_ = SceneOf(wall_scene_, device, params_.quality, [&] {
    return NewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE, wall_vertex_, wall_index_, 0, wall_index_.size() / 3,
                       params_.quality);
  }, false);
  if (const core::Status s = Commit(wall_scene_, device, "the field-of-view walls"); !s.ok()) return s;
  // Every tile's scene holds the earlier image now: each is rebuilt (in place) on first use.
  tile_once_ = std::make_unique<std::once_flag[]>(tiles_.size());
  tiles_built_ = 0;
  if (params_.tile_blocks > 0 || tiles_.empty()) return core::Status::Ok();
  // One scene: built now.
  Tile& all = tiles_.front();
  std::call_once(tile_once_[0], [&] {
    all.ok = BuildTile(&all).ok();
    tiles_built_ = 1;
  });
  return all.ok ? core::Status::Ok() : core::Status::Internal("embree: building the depth mesh failed");
}

std::unique_ptr<DepthMesh> DepthMeshCache::Take() {
  std::lock_guard<std::mutex> lock(mutex_);
  return std::move(spare_);
}

void DepthMeshCache::Give(std::unique_ptr<DepthMesh> mesh) {
  std::lock_guard<std::mutex> lock(mutex_);
  spare_ = std::move(mesh);
}

core::Expected<std::unique_ptr<DepthMesh>> DepthMeshCache::Build(const core::DepthImage& depth,
                                                                 const core::Camera& camera,
                                                                 const DepthMeshParams& params) {
  std::unique_ptr<DepthMesh> mesh = Take();
  if (mesh && mesh->Reusable(camera, params)) {
    if (const core::Status s = mesh->Rebuild(depth, camera); !s.ok()) return s;  // e.g. the image's size
    return mesh;
  }
  return DepthMesh::Build(depth, camera, params);
}

DepthMesh::~DepthMesh() {
  if (wall_scene_ != nullptr) rtcReleaseScene(wall_scene_);
  for (Tile& t : tiles_)
    if (t.scene != nullptr) rtcReleaseScene(t.scene);
}

bool DepthMesh::InView(const Vec3& p) const {
  if (!(p.z() > 0.0)) return false;
  const core::Vec2 uv = camera_.Project(p);
  return uv.x() >= -0.5 && uv.x() <= camera_.width - 0.5 && uv.y() >= -0.5 && uv.y() <= camera_.height - 0.5;
}

bool DepthMesh::Occluded(const Vec3& p) const {
  // Embree asserts on rays with non-finite components: such a point counts as hidden.
  if (!p.allFinite()) return true;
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
  auto hits = [&](RTCScene scene) {
    ray.tfar = 1.0f;
    rtcOccluded1(scene, &context, &ray);
    return ray.tfar < 0.0f;  // Embree sets tfar to −inf on a hit
  };
  if (hits(wall_scene_)) return true;
  // The segment's image is p's pixel (Tiles, header); a p at or behind the camera's plane asks
  // every tile.
  const double inf = std::numeric_limits<double>::infinity();
  double u0 = -inf, u1 = inf, v0 = -inf, v1 = inf;
  if (p.z() > 0.0) {
    const core::Vec2 uv = camera_.Project(p);
    u0 = u1 = uv.x();
    v0 = v1 = uv.y();
  }
  bool occluded = false;
  const double z_hi = p.z() + 1e-6 * (1.0 + std::fabs(p.z()));  // the segment is no deeper than p
  ForTilesIn(u0, u1, v0, v1, [&](int t) {
    if (!(tiles_[static_cast<std::size_t>(t)].z_min <= z_hi)) return true;
    if (!EnsureTile(t)) occluded = true;  // a tile that could not be built hides everything
    else if (tiles_[static_cast<std::size_t>(t)].scene != nullptr) occluded = hits(tiles_[static_cast<std::size_t>(t)].scene);
    return !occluded;
  });
  return occluded;
}

double DepthMesh::NearestDistance(const Vec3& p, double radius) const { return Query(p, radius, false); }

bool DepthMesh::AnyWithin(const Vec3& p, double radius) const { return Query(p, radius, true) < radius; }

double DepthMesh::Query(const Vec3& p, double radius, bool any) const {
  // A non-finite point or radius never reaches Embree: it counts as touching the mesh.
  if (!p.allFinite() || !std::isfinite(radius)) return 0.0;
  RTCPointQuery query;
  query.x = static_cast<float>(p.x());
  query.y = static_cast<float>(p.y());
  query.z = static_cast<float>(p.z());
  query.time = 0.0f;
  query.radius = static_cast<float>(radius);
  RTCPointQueryContext context;
  const double r2 = radius * radius;
  DepthMeshAccess::Query q{this, p, r2, any, nullptr};
  auto ask = [&](RTCScene scene, const unsigned* quads) {
    query.radius = static_cast<float>(radius);
    rtcInitPointQueryContext(&context);
    q.quads = quads;
    rtcPointQuery(scene, &query, &context, &DepthMeshAccess::Callback, &q);
    return !(any && q.best2 < r2);  // go on unless `any` found one
  };
  if (ask(wall_scene_, nullptr)) {
    double u0, u1, v0, v1;
    camera_.BallImageBounds(p, radius, &u0, &u1, &v0, &v1);
    bool failed = false;
    // A tile whose depth range misses [Z − r, Z + r] holds no triangle within r of p: it is
    // neither asked nor built (the slack covers the float vertices).
    const double z_lo = p.z() - radius - 1e-6 * (1.0 + std::fabs(p.z())), z_hi = p.z() + radius + 1e-6 * (1.0 + std::fabs(p.z()));
    ForTilesIn(u0, u1, v0, v1, [&](int t) {
      const Tile& tile = tiles_[static_cast<std::size_t>(t)];
      if (!(tile.z_max >= z_lo && tile.z_min <= z_hi)) return true;
      if (!EnsureTile(t)) failed = true;  // a tile that could not be built touches everything
      if (failed) return false;
      return tile.scene == nullptr || ask(tile.scene, mesh_index_.data() + 4 * tile.first);
    });
    if (failed) return 0.0;
  }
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

bool DepthMesh::Covers(const core::Trajectory& traj_C, double radius) const {
  if (!(params_.max_depth < std::numeric_limits<double>::infinity())) return true;
  double P[6];
  core::AxisBezier(traj_C, 2, 0.0, traj_C.duration(), P);
  return *std::max_element(P, P + 6) <= params_.max_depth - radius;
}

TrajectoryCheck DepthMesh::CheckTrajectory(const core::Trajectory& traj, double radius, double spacing,
                                           CheckMode mode) const {
  const double T = traj.duration();
  const double vmax = core::SpeedBound(traj);  // bezier.h
  const double count = std::ceil(vmax * T / spacing);
  TrajectoryCheck out;
  // A non-finite trajectory, or one that would need more samples than an int holds, is not
  // verified (the input limits in limits.h keep real ones far below this).
  if (!(count < static_cast<double>(std::numeric_limits<int>::max() - 1))) {
    out.free = false;
    out.max_violation_m = out.max_excess_m = std::numeric_limits<double>::infinity();
    return out;
  }
  const int n = std::max(1, static_cast<int>(count));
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
    // max_excess_m only grows: past 0, free_within_tolerance() is decided.
    if (mode == CheckMode::kTolerance && !out.free_within_tolerance()) return out;
  }
  if (mode == CheckMode::kVerdict) out.max_violation_m = out.max_excess_m = 0.0;
  return out;
}

}  // namespace paplan::kernels
