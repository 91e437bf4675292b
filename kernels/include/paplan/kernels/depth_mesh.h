// The Embree verifier of the pyramid collision check (SPEC §5, "Embree verification").
//
// Frame and units: the camera frame C of the depth image (x right, y down, z forward), metres.
// Pixels as in core/pyramid.h: pixel (i, j) is centred on the image point (i, j).
//
// The scene, one per depth image:
//   - The depth mesh. Every pixel with a finite depth after the invalid-depth policy (so
//     `occupied` and `max_range` pixels are obstacles, `free` ones are holes) is a vertex at
//     its deprojected centre. Each 2×2 block of such neighbours gives two triangles; a block
//     with three gives the one triangle they span. Blocks are never cut at depth jumps: the
//     triangles across a jump close off the volume the near surface hides.
//   - The field-of-view walls: the four side planes of the view frustum through the outer
//     pixel edges (u = −½, u = W − ½, v = −½, v = H − ½), from depth min_check_depth l to
//     `far`. With them the point query sees the occupied space outside the view.
// A point p with Z ≥ l is verified free with radius r when it is inside the field of view, the
// segment from the camera centre to p hits nothing (rtcOccluded1), and no scene point lies
// within r of p (rtcPointQuery, closest point on each candidate triangle).
//
// Clearance(p, r) folds this into one signed number in [−r, r]: the distance to the nearest
// scene point (capped at r) when p is visible, and minus that distance (capped at r) when p is
// hidden behind the mesh or outside the view. The violation of p is r − Clearance(p, r), in
// [0, 2r]; p is free iff it is 0, and a hidden or out-of-view p always violates by ≥ r.
//
// Tiles (DepthMeshParams::tile_blocks > 0). Every triangle belongs to one 2×2 block of pixels
// and projects into it (a triangle through the camera centre's rays at its vertices' pixels
// projects onto the 2D triangle of those pixels). So a triangle within r of p lies in a block
// that meets the image of p's ball, which is inside the image of the ball's bounding box
// (Camera::BallImageBounds) and that has a vertex as deep as Z − r or deeper and one as shallow as Z + r
// or shallower, and a triangle that cuts the segment from the camera centre to p lies in a
// block that holds p's pixel. A query asks the tiles of those blocks, one pixel of margin
// added for float rounding, building each on first use, and the walls (a scene of their own):
// it meets every triangle the one-scene mesh would meet, so its answer is the same.
//
// Thread safety: after Build, every query is const and may run on many threads at once (a
// tile is built once, under its own once_flag, by the first query that needs it).
// Build must not run inside a cancellable TBB context: Embree builds with TBB, and a cancelled
// parent would abandon the BVH half-way. Build commits the scene under its own isolated TBB
// task_group_context, so a caller's cancellation cannot reach it.
#pragma once

#include <embree3/rtcore.h>

#include <atomic>
#include <limits>
#include <memory>
#include <mutex>
#include <vector>

#include "paplan/core/camera.h"
#include "paplan/core/depth_image.h"
#include "paplan/core/status.h"
#include "paplan/core/trajectory.h"

namespace paplan::kernels {

struct DepthMeshParams {
  double min_check_depth = 1.0;  // l, m: where the walls start and checking begins
  // LOW (Embree's Morton builder, for dynamic scenes) builds a 640×480 mesh about 3× faster
  // than MEDIUM for about 1.5× slower queries; a frame builds one mesh and verifies a handful
  // of trajectories, so the build is what counts (docs/collision.md).
  RTCBuildQuality quality = RTC_BUILD_QUALITY_LOW;
  // Leave out every triangle whose three vertices lie deeper than this (m). Such a triangle is
  // farther than r from any point with Z ≤ max_depth − r and cannot cut the segment from the
  // camera centre to it, so the mesh answers every query about those points exactly as the
  // full mesh does (Covers() says whether a trajectory is among them). +∞: the full mesh.
  double max_depth = std::numeric_limits<double>::infinity();
  // 0: one Embree scene over the whole image, built by Build. n > 0: the image's 2×2 blocks in
  // square tiles of n × n, one scene each, built the first time a query reaches the tile (see
  // "Tiles" below): a frame that verifies a few trajectories builds the part of the mesh they
  // come near, not all of it. Both answer every query identically.
  int tile_blocks = 0;
};

// max(1 cm, Z/f): one pixel's footprint at depth Z, with f the smaller focal length (SPEC §5).
double VerificationTolerance(double depth, const core::Camera& camera);

// kFull measures every sample's violation (for trajectories the pyramids accepted: the
// soundness check needs the largest one); kTolerance measures them as kFull does but stops at
// the first sample beyond its VerificationTolerance, so free_within_tolerance() is kFull's and
// the other fields are those of the samples up to it (the safety net's verdict); kVerdict only
// decides free or not (no tolerance), and stops at the first sample that is not free, with point
// queries that stop at the first triangle in range.
enum class CheckMode { kFull, kTolerance, kVerdict };

// Embree's verdict on one trajectory, sampled at spacing ≤ `spacing` along the path. In
// kVerdict mode the two violation fields are 0 for a free trajectory and NaN otherwise.
struct TrajectoryCheck {
  int samples = 0;                // samples at depth ≥ l
  bool free = true;               // every sample verified free (violation 0)
  double max_violation_m = 0.0;   // largest violation over the samples, ≥ 0
  double max_excess_m = -1e300;   // largest violation − VerificationTolerance(Z)
  // Free within the soundness tolerance: every sample violates by at most max(1 cm, Z/f).
  bool free_within_tolerance() const { return max_excess_m <= 0.0; }
};

class DepthMesh {
 public:
  // What Build checks before it builds: a non-empty image whose size matches the camera.
  static core::Status CheckInput(const core::DepthImage& depth, const core::Camera& camera);
  // camera must match the image size. Embree errors are returned as kInternal.
  static core::Expected<std::unique_ptr<DepthMesh>> Build(const core::DepthImage& depth, const core::Camera& camera,
                                                          const DepthMeshParams& params);
  ~DepthMesh();
  DepthMesh(const DepthMesh&) = delete;
  DepthMesh& operator=(const DepthMesh&) = delete;

  // The signed clearance of p (header), in [−radius, radius].
  double Clearance(const core::Vec3& p_C, double radius) const;
  // Unsigned distance from p to the nearest scene point within radius (radius if none).
  double NearestDistance(const core::Vec3& p_C, double radius) const;
  // Whether some scene point lies within radius of p (stops at the first one found).
  bool AnyWithin(const core::Vec3& p_C, double radius) const;
  // Verified free: in view, not hidden, nothing within radius.
  bool IsFree(const core::Vec3& p_C, double radius) const;
  bool InView(const core::Vec3& p_C) const;
  bool Occluded(const core::Vec3& p_C) const;  // the segment from the camera centre to p hits

  // Samples traj_C (camera frame) at times uniform in [0, T] whose spacing along the path is at
  // most `spacing` (from a bound on the speed: the hull of the velocity's Bézier points), and
  // checks every sample at depth ≥ l with radius r.
  TrajectoryCheck CheckTrajectory(const core::Trajectory& traj_C, double radius, double spacing,
                                  CheckMode mode = CheckMode::kFull) const;

  // Rebuilds this mesh in place for a new image of the same size (and camera size); Embree
  // reuses its memory. Fails (InvalidArgument) on a size change: then Build a new one.
  core::Status Rebuild(const core::DepthImage& depth, const core::Camera& camera);
  // Whether Rebuild can take an image of this camera with these params.
  bool Reusable(const core::Camera& camera, const DepthMeshParams& params) const;

  // Whether every point of traj_C stays at Z ≤ max_depth − radius (from the hull of its Bézier
  // depth control points), so that this mesh's verdicts on it are the full mesh's.
  bool Covers(const core::Trajectory& traj_C, double radius) const;

  int mesh_triangles() const { return triangles_; }
  // Tiles in all, and those built so far (1 and 1 without tiles).
  int tiles() const { return static_cast<int>(tiles_.size()); }
  int tiles_built() const;
  const core::Camera& camera() const { return camera_; }
  double min_check_depth() const { return params_.min_check_depth; }

 private:
  DepthMesh() = default;
  friend struct DepthMeshAccess;
  // One tile's Embree scene over the quads [first, first + count) of mesh_index_, which covers
  // blocks [u0, u1) × [v0, v1). Built (or rebuilt in place) by EnsureTile.
  struct Tile {
    int u0 = 0, u1 = 0, v0 = 0, v1 = 0;
    std::size_t first = 0, count = 0;
    float z_min = 0.0f, z_max = 0.0f;  // the depth range of its triangles' vertices (empty: min > max)
    RTCScene scene = nullptr;
    bool ok = false;  // the last build succeeded
  };
  double Query(const core::Vec3& p_C, double radius, bool any) const;
  core::Status Fill(const core::DepthImage& depth);  // the buffers, then the Embree builds
  void LayOutTiles(int W, int H);
  // Builds tile t if no query has yet; false when its build failed.
  bool EnsureTile(int t) const;
  core::Status BuildTile(Tile* tile) const;
  // The tiles whose blocks meet pixels [u0, u1] × [v0, v1] (clamped to the image), as f(t).
  template <typename F>
  bool ForTilesIn(double u0, double u1, double v0, double v1, F f) const;

  core::Camera camera_;
  DepthMeshParams params_;
  RTCScene wall_scene_ = nullptr;
  // Copies of the geometry, read by the point-query callback.
  std::vector<float> mesh_vertex_, wall_vertex_;       // xyz
  std::vector<unsigned> mesh_index_, wall_index_;      // quads tile by tile; unused slots are NaN
  int triangles_ = 0;                                  // mesh triangles in use
  double far_depth_ = 0.0;
  int blocks_u_ = 0, blocks_v_ = 0, tile_side_ = 1, tiles_u_ = 0;
  mutable std::vector<Tile> tiles_;
  mutable std::unique_ptr<std::once_flag[]> tile_once_;
  mutable std::atomic<int> tiles_built_{0};
};

// Keeps the last frame's mesh so that the next frame of the same size rebuilds it in place
// instead of allocating a new BVH (at 640×480 the allocation is most of a fresh build).
// A planner that runs frame after frame keeps one; thread-safe.
class DepthMeshCache {
 public:
  // The mesh of depth: the kept one rebuilt when it fits, else a new one.
  core::Expected<std::unique_ptr<DepthMesh>> Build(const core::DepthImage& depth, const core::Camera& camera,
                                                   const DepthMeshParams& params);
  // Keeps mesh for the next Build (the previous spare, if any, is released).
  void Give(std::unique_ptr<DepthMesh> mesh);

 private:
  std::unique_ptr<DepthMesh> Take();
  std::mutex mutex_;
  std::unique_ptr<DepthMesh> spare_;
};

}  // namespace paplan::kernels
