#include "sim/world.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "paplan/kernels/embree_device.h"
#include "sim/random.h"

namespace paplan::sim {

namespace {

double BoxDistance(const Box& b, const Vec3& p) {
  const Vec3 q = (p - b.center).cwiseAbs() - b.half;
  return q.cwiseMax(0.0).norm();
}

double CylinderDistance(const Cylinder& c, const Vec3& p) {
  const double radial = std::hypot(p.x() - c.base.x(), p.y() - c.base.y()) - c.radius;
  const double vertical = std::max(c.base.z() - p.z(), p.z() - (c.base.z() + c.height));
  return std::hypot(std::max(radial, 0.0), std::max(vertical, 0.0));
}

double PlaneDistance(const Plane& pl, const Vec3& p) {
  const Vec3 d = p - pl.center;
  const double lu = pl.u.norm(), lv = pl.v.norm();
  const double s = std::clamp(d.dot(pl.u) / lu, -lu, lu);
  const double t = std::clamp(d.dot(pl.v) / lv, -lv, lv);
  const Vec3 closest = pl.center + s * pl.u / lu + t * pl.v / lv;
  return (p - closest).norm();
}

// The faces of a box that can carry landmarks: all but the one facing down (on the floor).
struct BoxFace {
  Vec3 normal, u, v;  // outward normal and the face's half-extent vectors
};
std::vector<BoxFace> VisibleBoxFaces(const Box& b) {
  const Vec3 hx = b.half.x() * Vec3::UnitX(), hy = b.half.y() * Vec3::UnitY(), hz = b.half.z() * Vec3::UnitZ();
  return {{Vec3::UnitX(), hy, hz}, {-Vec3::UnitX(), hy, hz}, {Vec3::UnitY(), hx, hz},
          {-Vec3::UnitY(), hx, hz}, {Vec3::UnitZ(), hx, hy}};
}

Landmark SampleOnSurface(const Primitive& p, int index, Rng& rng) {
  Landmark l;
  l.primitive = index;
  switch (p.kind) {
    case PrimitiveKind::kBox: {
      const std::vector<BoxFace> faces = VisibleBoxFaces(p.box);
      double total = 0.0;
      for (const BoxFace& f : faces) total += f.u.norm() * f.v.norm();
      double pick = Uniform(rng, 0.0, total);
      std::size_t k = 0;
      while (k + 1 < faces.size() && pick >= faces[k].u.norm() * faces[k].v.norm()) {
        pick -= faces[k].u.norm() * faces[k].v.norm();
        ++k;
      }
      const BoxFace& f = faces[k];
      const Vec3 face_center = p.box.center + f.normal.cwiseProduct(p.box.half);
      const double s = Uniform(rng, -1.0, 1.0);
      l.position = face_center + s * f.u + Uniform(rng, -1.0, 1.0) * f.v;
      l.normal = f.normal;
      break;
    }
    case PrimitiveKind::kCylinder: {
      const double a = Uniform(rng, 0.0, 2.0 * M_PI);
      const Vec3 radial(std::cos(a), std::sin(a), 0.0);
      const double z = Uniform(rng, 0.0, p.cylinder.height);
      l.position = p.cylinder.base + p.cylinder.radius * radial + z * Vec3::UnitZ();
      l.normal = radial;
      break;
    }
    case PrimitiveKind::kPlane: {
      const double s = Uniform(rng, -1.0, 1.0);
      l.position = p.plane.center + s * p.plane.u + Uniform(rng, -1.0, 1.0) * p.plane.v;
      l.normal = p.plane.Normal();
      break;
    }
  }
  return l;
}

Status ValidatePrimitive(const Primitive& p, std::size_t index) {
  const std::string where = "world primitive " + std::to_string(index) + " (" + p.label + ")";
  if (!(p.feature_density >= 0.0 && std::isfinite(p.feature_density)))
    return Status::InvalidArgument(where + ": feature_density must be finite and >= 0");
  switch (p.kind) {
    case PrimitiveKind::kBox:
      if (!(p.box.half.minCoeff() > 0.0)) return Status::InvalidArgument(where + ": box half extents must be > 0");
      break;
    case PrimitiveKind::kCylinder:
      if (!(p.cylinder.radius > 0.0 && p.cylinder.height > 0.0))
        return Status::InvalidArgument(where + ": cylinder radius and height must be > 0");
      break;
    case PrimitiveKind::kPlane:
      if (!(p.plane.u.norm() > 0.0 && p.plane.v.norm() > 0.0) ||
          std::abs(p.plane.u.normalized().dot(p.plane.v.normalized())) > 1e-9)
        return Status::InvalidArgument(where + ": plane u and v must be non-zero and perpendicular");
      break;
  }
  return Status::Ok();
}

}  // namespace

Plane VerticalPlane(const Vec3& center, const Vec3& normal, double half_width, double half_height) {
  const Vec3 n = Vec3(normal.x(), normal.y(), 0.0).normalized();
  Plane p;
  p.center = center;
  p.u = half_width * Vec3::UnitZ().cross(n);  // (z × n) × z = n: the front faces along normal
  p.v = half_height * Vec3::UnitZ();
  return p;
}

Plane HorizontalPlane(const Vec3& center, double half_x, double half_y, bool facing_up) {
  Plane p;
  p.center = center;
  p.u = half_x * Vec3::UnitX();
  p.v = (facing_up ? half_y : -half_y) * Vec3::UnitY();
  return p;
}

double Primitive::Distance(const Vec3& p) const {
  switch (kind) {
    case PrimitiveKind::kBox: return BoxDistance(box, p);
    case PrimitiveKind::kCylinder: return CylinderDistance(cylinder, p);
    case PrimitiveKind::kPlane: return PlaneDistance(plane, p);
  }
  return 0.0;
}

double Primitive::SurfaceArea() const {
  switch (kind) {
    case PrimitiveKind::kBox: {
      double a = 0.0;
      for (const BoxFace& f : VisibleBoxFaces(box)) a += 4.0 * f.u.norm() * f.v.norm();
      return a;
    }
    case PrimitiveKind::kCylinder: return 2.0 * M_PI * cylinder.radius * cylinder.height;
    case PrimitiveKind::kPlane: return 4.0 * plane.u.norm() * plane.v.norm();
  }
  return 0.0;
}

void AppendMesh(const Primitive& p, std::vector<Vec3>* vertices, std::vector<Eigen::Vector3i>* triangles) {
  const int base = static_cast<int>(vertices->size());
  auto quad = [&](int a, int b, int c, int d) {
    triangles->emplace_back(base + a, base + b, base + c);
    triangles->emplace_back(base + a, base + c, base + d);
  };
  switch (p.kind) {
    case PrimitiveKind::kBox: {
      for (int i = 0; i < 8; ++i) {
        const Vec3 sign((i & 1) ? 1.0 : -1.0, (i & 2) ? 1.0 : -1.0, (i & 4) ? 1.0 : -1.0);
        vertices->push_back(p.box.center + sign.cwiseProduct(p.box.half));
      }
      quad(0, 1, 3, 2);  // z−
      quad(4, 5, 7, 6);  // z+
      quad(0, 1, 5, 4);  // y−
      quad(2, 3, 7, 6);  // y+
      quad(0, 2, 6, 4);  // x−
      quad(1, 3, 7, 5);  // x+
      break;
    }
    case PrimitiveKind::kCylinder: {
      const int n = kCylinderSegments;
      const Cylinder& c = p.cylinder;
      for (int i = 0; i < n; ++i) {
        const double a = 2.0 * M_PI * i / n;
        const Vec3 r = c.radius * Vec3(std::cos(a), std::sin(a), 0.0);
        vertices->push_back(c.base + r);
        vertices->push_back(c.base + r + c.height * Vec3::UnitZ());
      }
      vertices->push_back(c.base);
      vertices->push_back(c.base + c.height * Vec3::UnitZ());
      for (int i = 0; i < n; ++i) {
        const int j = (i + 1) % n;
        quad(2 * i, 2 * j, 2 * j + 1, 2 * i + 1);
        triangles->emplace_back(base + 2 * n, base + 2 * j, base + 2 * i);              // bottom cap
        triangles->emplace_back(base + 2 * n + 1, base + 2 * i + 1, base + 2 * j + 1);  // top cap
      }
      break;
    }
    case PrimitiveKind::kPlane: {
      const Plane& pl = p.plane;
      vertices->push_back(pl.center - pl.u - pl.v);
      vertices->push_back(pl.center + pl.u - pl.v);
      vertices->push_back(pl.center + pl.u + pl.v);
      vertices->push_back(pl.center - pl.u + pl.v);
      quad(0, 1, 2, 3);
      break;
    }
  }
}

World::SceneHolder::~SceneHolder() {
  if (scene != nullptr) rtcReleaseScene(scene);
}

int World::Add(PrimitiveKind kind, double density, std::string label, bool obstacle, Primitive p) {
  p.kind = kind;
  p.feature_density = density;
  p.label = std::move(label);
  p.obstacle = obstacle;
  primitives_.push_back(std::move(p));
  scene_.reset();  // the geometry changed: Build() again
  return static_cast<int>(primitives_.size()) - 1;
}

int World::AddBox(const Box& b, double density, std::string label, bool obstacle) {
  Primitive p;
  p.box = b;
  return Add(PrimitiveKind::kBox, density, std::move(label), obstacle, std::move(p));
}

int World::AddCylinder(const Cylinder& c, double density, std::string label, bool obstacle) {
  Primitive p;
  p.cylinder = c;
  return Add(PrimitiveKind::kCylinder, density, std::move(label), obstacle, std::move(p));
}

int World::AddPlane(const Plane& pl, double density, std::string label, bool obstacle) {
  Primitive p;
  p.plane = pl;
  return Add(PrimitiveKind::kPlane, density, std::move(label), obstacle, std::move(p));
}

Status World::Build(std::uint64_t seed) {
  for (std::size_t i = 0; i < primitives_.size(); ++i) {
    Status s = ValidatePrimitive(primitives_[i], i);
    if (!s.ok()) return s;
  }
  if (primitives_.empty()) return Status::InvalidArgument("world " + name_ + ": has no primitives");

  // Landmarks: one stream per primitive, so adding a primitive leaves the others' landmarks be.
  landmarks_.clear();
  for (std::size_t i = 0; i < primitives_.size(); ++i) {
    Rng rng(DeriveSeed(seed, i));
    const Primitive& p = primitives_[i];
    const long long n = std::llround(p.feature_density * p.SurfaceArea());
    for (long long k = 0; k < n; ++k) landmarks_.push_back(SampleOnSurface(p, static_cast<int>(i), rng));
  }

  std::vector<Vec3> vertices;
  std::vector<Eigen::Vector3i> triangles;
  for (const Primitive& p : primitives_) AppendMesh(p, &vertices, &triangles);

  RTCDevice device = kernels::SharedEmbreeDevice();
  auto holder = std::make_shared<SceneHolder>();
  holder->scene = rtcNewScene(device);
  // Robust traversal: rays through a shared triangle edge (the diagonal of a wall) must not
  // slip through the crack.
  rtcSetSceneFlags(holder->scene, RTC_SCENE_FLAG_ROBUST);
  RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                         3 * sizeof(float), vertices.size()));
  auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                            3 * sizeof(unsigned), triangles.size()));
  if (vb == nullptr || ib == nullptr) {
    rtcReleaseGeometry(geom);
    return Status::Internal("world " + name_ + ": Embree could not allocate the mesh buffers");
  }
  for (std::size_t i = 0; i < vertices.size(); ++i)
    for (int k = 0; k < 3; ++k) vb[3 * i + k] = static_cast<float>(vertices[i][k]);
  for (std::size_t i = 0; i < triangles.size(); ++i)
    for (int k = 0; k < 3; ++k) ib[3 * i + k] = static_cast<unsigned>(triangles[i][k]);
  rtcCommitGeometry(geom);
  rtcAttachGeometry(holder->scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(holder->scene);
  const RTCError err = rtcGetDeviceError(device);
  if (err != RTC_ERROR_NONE)
    return Status::Internal("world " + name_ + ": Embree scene build failed with error " +
                            std::to_string(static_cast<int>(err)));
  triangle_count_ = static_cast<int>(triangles.size());
  scene_ = std::move(holder);
  return Status::Ok();
}

std::vector<Vec3> World::LandmarkPositions() const {
  std::vector<Vec3> out;
  out.reserve(landmarks_.size());
  for (const Landmark& l : landmarks_) out.push_back(l.position);
  return out;
}

namespace {

RTCRay MakeRay(const Vec3& origin, const Vec3& dir, double tfar) {
  RTCRay ray;
  ray.org_x = static_cast<float>(origin.x());
  ray.org_y = static_cast<float>(origin.y());
  ray.org_z = static_cast<float>(origin.z());
  ray.dir_x = static_cast<float>(dir.x());
  ray.dir_y = static_cast<float>(dir.y());
  ray.dir_z = static_cast<float>(dir.z());
  ray.tnear = 0.0f;
  ray.tfar = static_cast<float>(tfar);
  ray.mask = 0xFFFFFFFFu;
  ray.flags = 0;
  ray.time = 0.0f;
  return ray;
}

}  // namespace

bool World::Intersect(const Vec3& origin, const Vec3& dir, double* t) const {
  if (scene_ == nullptr) return false;
  RTCRayHit rh;
  rh.ray = MakeRay(origin, dir, std::numeric_limits<double>::infinity());
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  rtcIntersect1(scene_->scene, &ctx, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
  *t = rh.ray.tfar;
  return true;
}

bool World::Occluded(const Vec3& from, const Vec3& to, double margin) const {
  const Vec3 d = to - from;
  const double len = d.norm();
  if (scene_ == nullptr || len <= margin) return false;
  RTCRay ray = MakeRay(from, d, 1.0 - margin / len);
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  rtcOccluded1(scene_->scene, &ctx, &ray);
  return ray.tfar < 0.0f;  // Embree sets tfar to −∞ on a hit
}

double World::Distance(const Vec3& p) const {
  double d = std::numeric_limits<double>::infinity();
  for (const Primitive& prim : primitives_) d = std::min(d, prim.Distance(p));
  return d;
}

}  // namespace paplan::sim
