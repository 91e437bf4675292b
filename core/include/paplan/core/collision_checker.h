// The exact trajectory-in-union-of-pyramids collision check, and the per-frame pyramid set that
// every candidate of the frame shares (SPEC §5; RAPPIDS, Bucki et al. RA-L 2020).
//
// Frames and units: metres and seconds. All collision work is in the camera frame C of the
// depth image at its capture pose; CheckWorld maps a world-frame trajectory there with
// p_C(t) = R_CW (s(t) − t_WC), which keeps it quintic (trajectory.h coefficient order).
//
// The check (Check / CheckAgainst). A trajectory is free when every point at depth ≥
// min_check_depth l lies inside the union of pyramids. Exactly, with no sampling:
//   1. Split [0, T] at the real roots of Ż (monotonic-depth sections) and clip each section to
//      Z ≥ l (the crossing of Z = l is bracketed, so the clipped part is never too short).
//   2. Take the deep end t_d of a section. Find a pyramid that holds p(t_d) inside its
//      buffered faces with base ≥ Z(t_d), or build one seeded there (pyramid_builder.h). None:
//      the trajectory collides.
//   3. Along a monotonic section every point is at most as deep as p(t_d), so only the four
//      lateral faces matter. The face function n·p(t) (pyramid.h) is a quintic; its real roots
//      (Polynomial::RealRootsIn) give the crossing t_c nearest to t_d. [t_c, t_d] is inside, and
//      the rest of the section, with deep end t_c, goes back to step 2.
//   Roots come from Bernstein subdivision (bezier.h): a face whose Bernstein coefficients on the
//   section are all ≥ 0 is never crossed (convex hull), so a section well inside its pyramid
//   costs no root at all; the others are searched from the deep end, each face only beyond
//   the nearest crossing found so far. A trajectory that ends at rest has Ż = (t − T)² q(t),
//   so the depth turns are the roots of a quadratic. The float64 reference
//   (Polynomial::RealRootsIn) stays beside it for the tests.
//   Early rejections that change no verdict: a point at depth ≥ l that no pyramid can hold
//   (outside the field-of-view window, or on pixels shallower than its depth + r:
//   PyramidBuilder::MayContain) rejects at once. The end point, every section's shallow end
//   and its middle are screened so, before any root is computed.

// Concurrency design (docs/collision.md). One PyramidSet per depth frame, shared by every thread
// that checks that frame's candidates. The pyramids live in a fixed-capacity array that is only
// ever appended to; `count_` (atomic, release/acquire) says how many are published. Readers
// scan slots [0, count) without a lock: a published slot never changes. A check that needs a new
// pyramid builds it outside any lock (Build is const and allocation-free) and then, by mode:
//   - kImmediate (budget mode): appends it under `mutex_` and publishes it at once. Fast and
//     shared at once, but which pyramids exist depends on thread timing, so verdicts and counts
//     may differ between runs with more than one thread.
//   - kDeferred (deterministic mode): keeps it private to this check, which may reuse it, and
//     stages it under `mutex_` tagged (tag, build order). Publish(), called between batches
//     while no check runs, appends the staged pyramids in (tag, order) order. A verdict then
//     depends only on the trajectory and on what was published before its batch, never on the
//     thread count: the same rule SPEC §8 uses for the pruning bound.
// A build budget (seconds, as RAPPIDS: 1.81 ms per frame in its benchmark) and the capacity
// stop new builds; a check that then needs a pyramid reports a collision. Time budgets are not
// deterministic; use max_pyramids alone in deterministic mode.
#pragma once

#include <atomic>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <vector>

#include "paplan/core/depth_image.h"
#include "paplan/core/pyramid.h"
#include "paplan/core/pyramid_builder.h"
#include "paplan/core/trajectory.h"

namespace paplan::core {

enum class PublishMode { kImmediate, kDeferred };

struct CollisionConfig {
  PyramidParams pyramid;  // planning radius, min_check_depth, lookup buffer
  double max_build_seconds = std::numeric_limits<double>::infinity();  // per frame
  int max_pyramids = 1024;  // capacity of the set (published pyramids)
  int max_steps = 64;       // pyramid visits per trajectory before it is called colliding
  PublishMode publish = PublishMode::kImmediate;
};

struct CollisionVerdict {
  bool free = false;
  int pyramids_built = 0;     // successful builds by this check
  int build_attempts = 0;     // builds tried by this check, failed ones included
  std::int64_t build_ns = 0;  // time this check spent building pyramids
};

// One frame's pyramids. Check/CheckWorld are thread-safe; Publish must not overlap a Check.
class PyramidSet {
 public:
  // The image is copied. camera gives the intrinsics (its size must match the image) and its
  // mount; the capture pose defaults to the identity (world = camera frame).
  PyramidSet(const DepthImage& depth, const Camera& camera, const CollisionConfig& config);
  PyramidSet(const PyramidSet&) = delete;
  PyramidSet& operator=(const PyramidSet&) = delete;

  // The camera pose at capture, world frame: x_W = R_WC x_C + t_WC.
  void SetCameraPose(const Mat3& R_WC, const Vec3& t_WC);

  // Checks a camera-frame trajectory. tag orders staged pyramids in kDeferred mode (use the
  // candidate index); it is ignored in kImmediate mode.
  CollisionVerdict Check(const Trajectory& traj_C, std::uint64_t tag = 0);
  // Checks a world-frame trajectory (maps it with the capture pose first).
  CollisionVerdict CheckWorld(const Trajectory& traj_W, std::uint64_t tag = 0);

  // kDeferred: publishes the staged pyramids in (tag, build order) order, up to the capacity.
  void Publish();

  int size() const { return count_.load(std::memory_order_acquire); }
  const Pyramid& pyramid(int i) const { return slots_[static_cast<std::size_t>(i)]; }
  std::int64_t total_build_ns() const { return build_ns_.load(std::memory_order_relaxed); }
  std::int64_t total_build_attempts() const { return attempts_.load(std::memory_order_relaxed); }
  const PyramidBuilder& builder() const { return builder_; }
  const CollisionConfig& config() const { return config_; }
  const Mat3& R_CW() const { return R_CW_; }
  const Vec3& t_WC() const { return t_WC_; }

 private:
  struct Staged {
    std::uint64_t tag;
    int order;
    Pyramid pyramid;
  };
  class Lookup;  // the pyramid source of one check (collision_checker.cc)

  PyramidBuilder builder_;
  CollisionConfig config_;
  Mat3 R_CW_ = Mat3::Identity();
  Vec3 t_WC_ = Vec3::Zero();
  std::unique_ptr<Pyramid[]> slots_;
  std::atomic<int> count_{0};
  std::atomic<std::int64_t> build_ns_{0};
  std::atomic<std::int64_t> attempts_{0};
  std::mutex mutex_;             // guards appends to slots_ and staged_
  std::vector<Staged> staged_;   // kDeferred only
};

// The exact check against a fixed list of pyramids, building none: the same algorithm as
// PyramidSet::Check. Accepting means every point at depth ≥ l lies in the union (the test
// oracle is dense sampling). A lookup that finds no pyramid rejects.
// reference = true runs the float64 reference root finder (Polynomial::RealRootsIn) instead of
// the Bernstein one (bezier.h); the verdicts agree up to roots within rounding of each other.
bool CheckAgainst(const Trajectory& traj_C, const std::vector<Pyramid>& pyramids,
                  double min_check_depth, int max_steps = 64, bool reference = false);

// Building blocks, public for the tests.
namespace collision_detail {

// A section of monotonic depth, clipped to Z ≥ l: t_deep is its deepest end.
struct Section {
  double t_shallow, t_deep;
};
inline constexpr int kMaxSections = 8;  // Ż is a quartic: at most 5 monotonic pieces

// The monotonic-depth sections of traj on [0, T] with depth ≥ l somewhere; returns the count.
// Breaks at the roots of Ż: Bernstein isolation (bezier.h), or RealRootsIn for the reference.
int DepthSections(const Trajectory& traj, double min_check_depth, Section* out);
int DepthSectionsReference(const Trajectory& traj, double min_check_depth, Section* out);

// The crossing of a lateral face of P nearest to t_deep, between t_shallow and t_deep, from the
// real roots of the four face quintics n·p(t). False when there is none: then the whole section
// lies inside P's lateral faces (given that p(t_deep) does). The fast version skips a face whose
// Bernstein coefficients on the section are all ≥ 0 and searches the others from the deep end;
// the reference finds every root with Polynomial::RealRootsIn.
bool NearestCrossing(const Trajectory& traj, const Pyramid& P, const Section& s, double* t_cross);
bool NearestCrossingReference(const Trajectory& traj, const Pyramid& P, const Section& s, double* t_cross);

// Sufficient test: the Bézier control points of traj on [a, b] all satisfy P's four face
// inequalities, hence (convex hull) so does the curve.
bool HullInside(const Trajectory& traj, const Pyramid& P, double a, double b);

}  // namespace collision_detail

}  // namespace paplan::core
