// A short memory of depth frames with their poses, as free space (docs/safety.md, "Cleared: the
// frame, the blind zone and the frame memory"; in the spirit of NanoMap, Florence et al., ICRA
// 2018).
//
// The pyramids and the Embree mesh of a frame check a trajectory only from min_check_depth on
// and only inside the field of view. What lies nearer or beside the camera is checked here,
// against the frames the vehicle saw on its way, each at the pose its estimator gave then.
//
// A view certifies a ball B(p, ρ) when the ball lies in the free space the frame saw: p in the
// camera frame is (x, y, z) with z > ρ; the ball's image footprint (its exact bounding
// rectangle, from the planes through the camera centre tangent to the ball, plus one pixel on
// each side) lies inside the image; and every ray of that rectangle that crosses the ball
// sees its surface beyond the point where it leaves the ball. Then no surface the frame
// measured lies in the ball: a surface point q in it would be seen along its ray nearer than
// that ray's exit. (What the frame could not resolve, thinner than a pixel, is the tolerance
// SPEC §5 also allows the pyramids.) Invalid pixels count as the invalid-depth policy made
// them (depth_image.h). The test reads a min-pooled pyramid of the image: first whether the
// whole rectangle is deeper than the ball's far side z + ρ (the minimum over covering blocks,
// a superset); if not, ray by ray over blocks of at most 1/32 of the rectangle, each block's
// centre ray standing for its rays with the ball grown by the block's angular half-diagonal
// and a pixel, at the ball's far side. Both err only towards "not free".
//
// Uncertainty between frames: a view's pose is the estimate at its capture, and the estimate
// drifts. A trajectory is given in the current estimate's frame, so the true offset between a
// sample and a remembered view differs from the estimated one by the drift accumulated since
// that view. The memory bounds it by drift_per_m times the estimated path length flown since
// the view (odometer), plus the jumps of the estimate since then (AddJump), and checks the ball
// with ρ = r + that bound. The current view has none.
//
// Keyframes: the newest frame is always the current view. When the next frame arrives it is
// kept as a keyframe if it lies keyframe_distance or keyframe_angle away from the newest
// keyframe (or there is none), the oldest going when there are more than `frames`. A vehicle
// that hovers therefore keeps the frames of its approach, which saw the space it hovers in.
//
// The launch ball: the first frame after Reset cannot see beside or just in front of the
// vehicle (the camera's frustum is narrower than the planning sphere there), and no earlier
// frame exists. The ball of radius launch_clearance around the first frame's position is
// assumed free (the vehicle is launched in a clear spot), ageing with the drift like a view.
// Its default, 1.5 m ≈ min_check_depth + radius_plan, is the assumption RAPPIDS makes of every
// frame (the first min_check_depth of a trajectory, swept by the planning sphere, is free),
// made here once, at launch. Above a configured floor (z_floor) the ball is cut at the floor.
//
// Cleared balls: the samples of each trajectory the planner chose, with the planning-radius
// balls a view cleared round them (the frame's own among them), are kept with
// the odometer at that frame (AddCleared). Such a ball stays free in a static world; what ages
// is where it lies in the current estimate's frame, by the same drift bound d as a view. A
// later sample p is held by it when the vehicle's true ball fits inside it after the drift:
// |p − c| + radius_true + d ≤ r_c (ClearedHolds). That is the certificate the receding horizon
// already keeps an incumbent on (docs/safety.md, "Safety of the receding horizon", item 3),
// given to every trajectory that stays within δ − d of a cleared sample (δ = r_c − radius_true,
// 0.2 m): a turn in place where the vehicle rests, the first decimetres of every candidate
// along the one being flown, a way back along the flown path. A sample so held is not itself
// kept as cleared (its ball is only radius_true + d), so the certificates never chain.
#pragma once

#include <cstdint>
#include <deque>
#include <unordered_map>
#include <vector>

#include "paplan/core/camera.h"
#include "paplan/core/depth_image.h"
#include "paplan/core/trajectory.h"
#include "paplan/core/types.h"

namespace paplan::core {

struct FrameMemoryConfig {
  int frames = 16;                 // keyframes kept besides the current view
  double keyframe_distance = 0.3;  // m, camera travel between keyframes
  double keyframe_angle = 0.26;    // rad (15°), camera rotation between keyframes
  double drift_per_m = 0.02;       // bound on the estimate's drift per metre flown
  double launch_clearance = 1.5;   // m, free ball assumed around the first frame's position
  bool has_floor = false;          // cut the launch ball at z_floor
  double z_floor = 0.0;
  bool keep_cleared = true;        // keep the chosen trajectories' cleared balls (above)
  double radius_true = 0.26;       // m, the vehicle's true radius: what a cleared ball must hold
};

// One depth frame as free space, at its capture pose (world frame: x_W = R_WC x_C + t_WC).
class DepthView {
 public:
  // odometer and jumped: the memory's at the frame (FrameMemory::odometer, jumped).
  DepthView(const DepthImage& depth, const Camera& camera, const Mat3& R_WC, const Vec3& t_WC, double odometer,
            double jumped = 0.0);

  // Whether the ball B(p_W, rho) lies in the free space this frame saw (the test above).
  bool BallFree(const Vec3& p_W, double rho) const;
  // The smallest depth over pixels [u0, u1] × [v0, v1] (inclusive, inside the image), or less:
  // the minimum over covering min-pool blocks.
  float MinDepthCovering(int u0, int v0, int u1, int v1) const;

  const Mat3& R_WC() const { return R_WC_; }
  const Vec3& t_WC() const { return t_WC_; }
  double odometer() const { return odometer_; }
  double jumped() const { return jumped_; }

 private:
  struct Level {
    int width, height;
    std::vector<float> min_depth;
  };
  std::vector<Level> levels_;  // levels_[k]: 2^k × 2^k blocks
  double fx_, fy_, cx_, cy_;
  Mat3 R_WC_;
  Vec3 t_WC_;
  double odometer_;
  double jumped_;
};

class FrameMemory {
 public:
  explicit FrameMemory(const FrameMemoryConfig& config = {}) : config_(config) {}
  // A new configuration for what comes next: the keyframe rule and count at the next Add (older
  // keyframes beyond the count are dropped then), the drift bound and the launch ball at the
  // next query. PlannerSession::Reconfigure calls it between frames.
  void set_config(const FrameMemoryConfig& config) { config_ = config; }

  // Forgets every view and the launch ball (a new flight).
  void Reset();
  // The frame becomes the current view (the previous one is kept as a keyframe or dropped, see
  // above). The first frame after Reset also places the launch ball at t_WC.
  void Add(const DepthImage& depth, const Camera& camera, const Mat3& R_WC, const Vec3& t_WC);

  // Whether the ball B(p_W, r) is free by the launch ball or by a view, each with r grown by
  // its drift bound: the current view first, then the keyframes, newest first.
  bool BallFree(const Vec3& p_W, double r) const;
  // Keeps the balls B(c, r) as cleared at the current odometer (keep_cleared; the oldest go
  // beyond kMaxCleared, and those whose drift bound has used up r − radius_true).
  void AddCleared(const std::vector<Vec3>& centres_W, double r);
  // Whether the vehicle's true ball at p_W lies in a cleared ball after its drift (above).
  bool ClearedHolds(const Vec3& p_W) const;
  // The samples of traj_W (TrajectoryFree's) whose balls of radius r a view clears (BallFree:
  // the current view among them, which clears what its image holds): what AddCleared keeps.
  // Samples held only by cleared balls are left out, so that holds never chain.
  std::vector<Vec3> SamplesFreeInViews(const Trajectory& traj_W, double r) const;
  // The centres of the cleared balls, oldest first (the way back along the flown path).
  std::vector<Vec3> ClearedCentres() const;
  int cleared() const { return static_cast<int>(cleared_.size()); }
  static constexpr int kMaxCleared = 4096;
  // The drift bound of a view, m: drift_per_m × the path flown since it, plus the jumps of the
  // estimate since it (AddJump).
  double DriftBound(const DepthView& view) const {
    return config_.drift_per_m * (odometer_ - view.odometer()) + (jumped_ - view.jumped());
  }
  // The estimate jumped by m metres (a re-localisation, a state off the trajectory being
  // flown: PlannerSession's off-track rule): everything remembered from before, the views, the
  // cleared balls and the launch ball, is m further from where the estimate puts it. Their
  // drift bounds grow by m, so a jump beyond a ball's margin leaves it clearing nothing.
  void AddJump(double m) {
    if (m > 0.0) jumped_ += m;
  }
  double jumped() const { return jumped_; }

  // Whether every sample of traj_W (spacing ≤ r/4, the safety net's) that `needs(p_W)` picks
  // has a free ball of radius r, or is held by a cleared ball.
  template <class Needs>
  bool TrajectoryFree(const Trajectory& traj_W, double r, Needs needs) const;

  const FrameMemoryConfig& config() const { return config_; }
  int keyframes() const { return static_cast<int>(keyframes_.size()); }
  bool has_current() const { return !current_.empty(); }
  double odometer() const { return odometer_; }

 private:
  FrameMemoryConfig config_;
  std::vector<DepthView> current_;    // zero or one view
  std::deque<DepthView> keyframes_;   // oldest first
  bool has_launch_ = false;
  Vec3 launch_center_ = Vec3::Zero();
  double odometer_ = 0.0;             // estimated camera path length since Reset, m
  double jumped_ = 0.0;               // the estimate's jumps since Reset, m (AddJump)

  struct Cleared {
    Vec3 centre;
    double radius;
    double odometer;
    double jumped;
  };
  // The cell of the cleared-ball grid that holds p (cells of kClearedCell, which exceeds every
  // margin r − radius_true the planner uses, so a query reads its cell and the 26 round it).
  static std::int64_t ClearedCell(const Vec3& p, int dx = 0, int dy = 0, int dz = 0);
  void IndexCleared();
  std::deque<Cleared> cleared_;  // oldest first
  std::unordered_map<std::int64_t, std::vector<int>> cleared_grid_;  // cell → indices into cleared_
};

// The sample times of traj at spatial spacing ≤ spacing (from its maximum speed), first and
// last included: the safety net's sampling (SPEC §5).
std::vector<double> SampleTimesAtSpacing(const Trajectory& traj, double spacing);

template <class Needs>
bool FrameMemory::TrajectoryFree(const Trajectory& traj_W, double r, Needs needs) const {
  for (const double t : SampleTimesAtSpacing(traj_W, r / 4.0)) {
    const Vec3 p = traj_W.Position(t);
    if (needs(p) && !BallFree(p, r) && !ClearedHolds(p)) return false;
  }
  return true;
}

}  // namespace paplan::core
