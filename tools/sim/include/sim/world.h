// Simulated worlds: solid primitives kept analytically for collision checks against the true
// geometry, the same primitives as one Embree triangle mesh for the sensors, and feature
// landmarks sampled on the surfaces (docs/simulator.md, "Worlds").
//
// Frames and units: the world frame W of SPEC §1 (z up), metres. Boxes are axis-aligned;
// cylinders are vertical (tree trunks); planes are finite rectangles (walls, floor, ground).
// A landmark lies on the analytic surface; it carries the outward normal of that surface so
// that the feature sensor can discard features seen from behind.
// Landmark density is set per primitive in features per square metre of visible surface:
// every box face except the one facing down, the lateral surface of a cylinder, and the front
// (normal) side of a plane. A primitive gets round(density × area) landmarks, uniformly placed,
// drawn from the seed given to Build().
// The mesh approximates a cylinder by an inscribed prism of kCylinderSegments sides, so the
// rendered surface lies at most r (1 − cos(π/kCylinderSegments)) inside the true one (1.2 mm
// for a 25 cm trunk); boxes and planes are exact.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <embree3/rtcore.h>

#include "paplan/core/status.h"
#include "paplan/core/types.h"

namespace paplan::sim {

using core::Expected;
using core::Mat3;
using core::Status;
using core::Vec2;
using core::Vec3;

inline constexpr int kCylinderSegments = 32;

struct Box {
  Vec3 center = Vec3::Zero();
  Vec3 half = Vec3::Constant(0.5);  // half extents along x, y, z, m
};

struct Cylinder {
  Vec3 base = Vec3::Zero();  // centre of the bottom disc
  double radius = 0.2;
  double height = 5.0;
};

// A rectangle centre ± s u ± t v (s, t in [−1, 1]); u and v are perpendicular half-extent
// vectors and the front side is along u × v.
struct Plane {
  Vec3 center = Vec3::Zero();
  Vec3 u = Vec3::UnitX();
  Vec3 v = Vec3::UnitY();
  Vec3 Normal() const { return u.cross(v).normalized(); }
};

// A vertical wall through center whose front faces the horizontal direction normal.
Plane VerticalPlane(const Vec3& center, const Vec3& normal, double half_width, double half_height);
// A floor (facing_up) or ceiling rectangle of half extents half_x × half_y.
Plane HorizontalPlane(const Vec3& center, double half_x, double half_y, bool facing_up);

enum class PrimitiveKind { kBox, kCylinder, kPlane };

struct Primitive {
  PrimitiveKind kind = PrimitiveKind::kBox;
  Box box;
  Cylinder cylinder;
  Plane plane;
  double feature_density = 0.0;  // landmarks per m² of visible surface
  std::string label;             // e.g. "wall", "tree"; shown in plots
  bool obstacle = true;          // false for the floor/ground: not drawn as an obstacle

  // Unsigned distance from p to the solid (0 inside or on it), m.
  double Distance(const Vec3& p) const;
  // Visible surface area, m² (see the header comment).
  double SurfaceArea() const;
};

struct Landmark {
  Vec3 position = Vec3::Zero();  // W, on the surface
  Vec3 normal = Vec3::UnitZ();   // outward unit normal
  int primitive = -1;            // index into World::primitives()
};

// A world under construction (Add*) and then built (Build) into landmarks and an Embree scene.
// Copies share the built, read-only scene; a built world is safe to query from many threads.
class World {
 public:
  explicit World(std::string name = "") : name_(std::move(name)) {}

  int AddBox(const Box& b, double density, std::string label, bool obstacle = true);
  int AddCylinder(const Cylinder& c, double density, std::string label, bool obstacle = true);
  int AddPlane(const Plane& p, double density, std::string label, bool obstacle = true);

  // Samples the landmarks from seed and builds the Embree scene on SharedEmbreeDevice().
  // Fails on a degenerate primitive (naming it) or an Embree error.
  Status Build(std::uint64_t seed);
  bool built() const { return scene_ != nullptr; }

  const std::string& name() const { return name_; }
  const std::vector<Primitive>& primitives() const { return primitives_; }
  const std::vector<Landmark>& landmarks() const { return landmarks_; }
  std::vector<Vec3> LandmarkPositions() const;
  RTCScene scene() const { return scene_ ? scene_->scene : nullptr; }
  int triangle_count() const { return triangle_count_; }

  // Embree queries (thread-safe). Intersect: the first hit of origin + t dir, t > 0, in units of
  // |dir| (false for none). Occluded: whether anything lies between from and margin short of to.
  bool Intersect(const Vec3& origin, const Vec3& dir, double* t) const;
  bool Occluded(const Vec3& from, const Vec3& to, double margin) const;

  // The distance from p to the nearest solid, m: the truth for collision checks
  // (a collision is Distance(p) <= radius_true).
  double Distance(const Vec3& p) const;

  // The mission: start pose, goal and the light level the paper used for this kind of scene.
  Vec3 start = Vec3(0.0, 0.0, 1.2);
  double start_yaw = 0.0;  // rad
  Vec3 goal = Vec3(4.0, 0.0, 1.2);
  double default_exposure_s = 0.008;
  // The part of the x-y plane worth plotting, m (min corner, max corner).
  Vec2 plot_min = Vec2(-1.0, -3.0), plot_max = Vec2(5.0, 3.0);

 private:
  struct SceneHolder {
    RTCScene scene = nullptr;
    ~SceneHolder();
  };
  int Add(PrimitiveKind kind, double density, std::string label, bool obstacle, Primitive p);

  std::string name_;
  std::vector<Primitive> primitives_;
  std::vector<Landmark> landmarks_;
  std::shared_ptr<const SceneHolder> scene_;
  int triangle_count_ = 0;
};

// The triangle mesh of one primitive, appended to vertices/indices (world frame).
void AppendMesh(const Primitive& p, std::vector<Vec3>* vertices, std::vector<Eigen::Vector3i>* triangles);

}  // namespace paplan::sim
