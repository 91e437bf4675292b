#include "paplan/core/frame_memory.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "paplan/core/feasibility.h"

namespace paplan::core {

namespace {

// The image interval [lo, hi] of the ball's projection along one axis: the planes through the
// camera centre that contain the other image axis and touch the ball, s = (a z ± ρ √(a² + z² −
// ρ²)) / (z² − ρ²) in normalised coordinates (a = x or y). Needs z > ρ.
void TangentInterval(double a, double z, double rho, double f, double c, double* lo, double* hi) {
  const double den = z * z - rho * rho;
  const double root = rho * std::sqrt(a * a + den);
  *lo = c + f * (a * z - root) / den;
  *hi = c + f * (a * z + root) / den;
}

}  // namespace

DepthView::DepthView(const DepthImage& depth, const Camera& camera, const Mat3& R_WC, const Vec3& t_WC,
                     double odometer, double jumped)
    : fx_(camera.fx),
      fy_(camera.fy),
      cx_(camera.cx),
      cy_(camera.cy),
      R_WC_(R_WC),
      t_WC_(t_WC),
      odometer_(odometer),
      jumped_(jumped) {
  Level base{depth.width(), depth.height(), std::vector<float>(depth.data(), depth.data() + depth.width() * depth.height())};
  levels_.push_back(std::move(base));
  while (levels_.back().width > 1 || levels_.back().height > 1) {
    const Level& below = levels_.back();
    Level up{(below.width + 1) / 2, (below.height + 1) / 2, {}};
    up.min_depth.assign(static_cast<std::size_t>(up.width) * up.height, std::numeric_limits<float>::infinity());
    for (int v = 0; v < below.height; ++v)
      for (int u = 0; u < below.width; ++u) {
        float& m = up.min_depth[static_cast<std::size_t>(v / 2) * up.width + u / 2];
        m = std::min(m, below.min_depth[static_cast<std::size_t>(v) * below.width + u]);
      }
    levels_.push_back(std::move(up));
  }
}

float DepthView::MinDepthCovering(int u0, int v0, int u1, int v1) const {
  // Blocks about an eighth of the rectangle's smaller side: at most ~10 × 10 reads, and the
  // covering blocks reach at most one block beyond the rectangle on each side.
  const int side = std::min(u1 - u0, v1 - v0) + 1;
  int k = 0;
  while (k + 1 < static_cast<int>(levels_.size()) && (2 << k) * 8 <= side) ++k;
  const Level& L = levels_[static_cast<std::size_t>(k)];
  float m = std::numeric_limits<float>::infinity();
  for (int v = v0 >> k; v <= v1 >> k; ++v)
    for (int u = u0 >> k; u <= u1 >> k; ++u) m = std::min(m, L.min_depth[static_cast<std::size_t>(v) * L.width + u]);
  return m;
}

bool DepthView::BallFree(const Vec3& p_W, double rho) const {
  const Vec3 p = R_WC_.transpose() * (p_W - t_WC_);
  if (!(p.z() > rho)) return false;  // the ball reaches the camera plane: the frame cannot see all of it
  double ulo, uhi, vlo, vhi;
  TangentInterval(p.x(), p.z(), rho, fx_, cx_, &ulo, &uhi);
  TangentInterval(p.y(), p.z(), rho, fy_, cy_, &vlo, &vhi);
  const int width = levels_[0].width, height = levels_[0].height;
  // Pixel centres are at integer coordinates; one pixel more on each side.
  const double u0 = std::floor(ulo + 0.5) - 1.0, u1 = std::floor(uhi + 0.5) + 1.0;
  const double v0 = std::floor(vlo + 0.5) - 1.0, v1 = std::floor(vhi + 0.5) + 1.0;
  if (!(u0 >= 0.0 && v0 >= 0.0 && u1 <= width - 1.0 && v1 <= height - 1.0)) return false;  // leaves the view
  const int iu0 = static_cast<int>(u0), iu1 = static_cast<int>(u1), iv0 = static_cast<int>(v0), iv1 = static_cast<int>(v1);
  // Fast: every pixel deeper than the ball's far side.
  if (MinDepthCovering(iu0, iv0, iu1, iv1) > p.z() + rho) return true;
  // Exact, ray by ray, on min-pooled blocks: a block's rays that cross the ball must all see
  // their surface beyond where they leave it. The block's centre ray stands for its rays with
  // the ball grown by the block's half-diagonal at the ball's far side.
  const int side = std::max(iu1 - iu0, iv1 - iv0) + 1;
  int k = 0;
  while (k + 1 < static_cast<int>(levels_.size()) && (side >> k) > 32) ++k;
  const Level& L = levels_[static_cast<std::size_t>(k)];
  const double block = static_cast<double>(1 << k);
  const double grow = (p.z() + rho) * 0.7072 * block / std::min(fx_, fy_) + (p.z() + rho) / std::min(fx_, fy_);
  const double R = rho + grow, cc = p.squaredNorm() - R * R;
  for (int bv = iv0 >> k; bv <= iv1 >> k; ++bv)
    for (int bu = iu0 >> k; bu <= iu1 >> k; ++bu) {
      const Vec3 d(((bu + 0.5) * block - 0.5 - cx_) / fx_, ((bv + 0.5) * block - 0.5 - cy_) / fy_, 1.0);
      // |Z d − p|² = R²: Z² |d|² − 2 Z d·p + |p|² − R² = 0; Z is the depth along the ray.
      const double a = d.squaredNorm(), b = d.dot(p), disc = b * b - a * cc;
      if (disc < 0.0) continue;  // the ray misses the (grown) ball
      const double z_exit = (b + std::sqrt(disc)) / a;
      if (!(L.min_depth[static_cast<std::size_t>(bv) * L.width + bu] > z_exit)) return false;
    }
  return true;
}

void FrameMemory::Reset() {
  current_.clear();
  keyframes_.clear();
  has_launch_ = false;
  odometer_ = 0.0;
  jumped_ = 0.0;
  cleared_.clear();
  cleared_grid_.clear();
}

void FrameMemory::Add(const DepthImage& depth, const Camera& camera, const Mat3& R_WC, const Vec3& t_WC) {
  if (!current_.empty()) {
    const DepthView& last = current_.front();
    odometer_ += (t_WC - last.t_WC()).norm();
    bool keep = keyframes_.empty();
    if (!keep) {
      const DepthView& newest = keyframes_.back();
      const double moved = (last.t_WC() - newest.t_WC()).norm();
      const Eigen::AngleAxisd turn(newest.R_WC().transpose() * last.R_WC());
      keep = moved >= config_.keyframe_distance || std::fabs(turn.angle()) >= config_.keyframe_angle;
    }
    if (keep && config_.frames > 0) {
      // A keyframe of (about) the same viewpoint is superseded: a vehicle turning round on the
      // spot keeps one view per direction, not the last `frames` of its turns, and the frames
      // of its approach, which saw the space round it from afar, stay.
      keyframes_.erase(std::remove_if(keyframes_.begin(), keyframes_.end(),
                                      [&](const DepthView& k) {
                                        const Eigen::AngleAxisd turn(k.R_WC().transpose() * last.R_WC());
                                        return (k.t_WC() - last.t_WC()).norm() < config_.keyframe_distance &&
                                               std::fabs(turn.angle()) < config_.keyframe_angle;
                                      }),
                       keyframes_.end());
      keyframes_.push_back(last);
      while (static_cast<int>(keyframes_.size()) > config_.frames) keyframes_.pop_front();
    }
    current_.clear();
  }
  if (!has_launch_) {
    has_launch_ = true;
    launch_center_ = t_WC;
  }
  current_.emplace_back(depth, camera, R_WC, t_WC, odometer_, jumped_);
}

bool FrameMemory::BallFree(const Vec3& p_W, double r) const {
  if (has_launch_) {
    const double rho = r + config_.drift_per_m * odometer_ + jumped_;
    if ((p_W - launch_center_).norm() + rho <= config_.launch_clearance &&
        (!config_.has_floor || p_W.z() - rho >= config_.z_floor))
      return true;
  }
  for (const DepthView& v : current_)
    if (v.BallFree(p_W, r + DriftBound(v))) return true;
  for (auto it = keyframes_.rbegin(); it != keyframes_.rend(); ++it)
    if (it->BallFree(p_W, r + DriftBound(*it))) return true;
  return false;
}

namespace {
// The cleared-ball grid's cell side, m: at least the largest margin r − radius_true a cleared
// ball can give (0.2 m with the defaults; AddCleared drops balls with a larger one to it).
constexpr double kClearedCell = 0.25;
}  // namespace

std::int64_t FrameMemory::ClearedCell(const Vec3& p, int dx, int dy, int dz) {
  // 21 bits a coordinate (cells of 0.25 m: ±262 km, far beyond limits::kMaxPosition), unsigned
  // so that the shifts are defined.
  const auto cell = [](double x, int d) {
    const double f = std::clamp(std::floor(x / kClearedCell), -1e6, 1e6);  // (a cast beyond int64 is undefined)
    const auto c = static_cast<std::int64_t>(f) + d + (std::int64_t{1} << 20);
    return static_cast<std::uint64_t>(c) & ((std::uint64_t{1} << 21) - 1);
  };
  return static_cast<std::int64_t>((cell(p.x(), dx) << 42) | (cell(p.y(), dy) << 21) | cell(p.z(), dz));
}

void FrameMemory::IndexCleared() {
  cleared_grid_.clear();
  for (int i = 0; i < static_cast<int>(cleared_.size()); ++i) cleared_grid_[ClearedCell(cleared_[i].centre)].push_back(i);
}

void FrameMemory::AddCleared(const std::vector<Vec3>& centres_W, double r) {
  if (!config_.keep_cleared) return;
  // A ball gives only its margin r − radius_true, capped at the grid's cell.
  const double radius = std::min(r, config_.radius_true + kClearedCell);
  if (!(radius > config_.radius_true)) return;
  for (const Vec3& c : centres_W)
    if (c.allFinite()) cleared_.push_back({c, radius, odometer_, jumped_});
  const auto spent = [&](const Cleared& b) {
    return config_.drift_per_m * (odometer_ - b.odometer) + (jumped_ - b.jumped) >= b.radius - config_.radius_true;
  };
  while (!cleared_.empty() && (static_cast<int>(cleared_.size()) > kMaxCleared || spent(cleared_.front())))
    cleared_.pop_front();
  IndexCleared();
}

bool FrameMemory::ClearedHolds(const Vec3& p_W) const {
  if (cleared_.empty() || !p_W.allFinite()) return false;
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dz = -1; dz <= 1; ++dz) {
        const auto it = cleared_grid_.find(ClearedCell(p_W, dx, dy, dz));
        if (it == cleared_grid_.end()) continue;
        for (const int i : it->second) {
          const Cleared& b = cleared_[static_cast<std::size_t>(i)];
          const double drift = config_.drift_per_m * (odometer_ - b.odometer) + (jumped_ - b.jumped);
          if ((p_W - b.centre).norm() + config_.radius_true + drift <= b.radius) return true;
        }
      }
  return false;
}

std::vector<Vec3> FrameMemory::SamplesFreeInViews(const Trajectory& traj_W, double r) const {
  std::vector<Vec3> free;
  for (const double t : SampleTimesAtSpacing(traj_W, r / 4.0)) {
    const Vec3 p = traj_W.Position(t);
    if (BallFree(p, r)) free.push_back(p);
  }
  return free;
}

std::vector<Vec3> FrameMemory::ClearedCentres() const {
  std::vector<Vec3> c;
  c.reserve(cleared_.size());
  for (const Cleared& b : cleared_) c.push_back(b.centre);
  return c;
}

std::vector<double> SampleTimesAtSpacing(const Trajectory& traj, double spacing) {
  const double T = traj.duration();
  const int n = std::max(2, static_cast<int>(std::ceil(MaxSpeed(traj) * T / spacing)) + 1);
  std::vector<double> t(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) t[static_cast<std::size_t>(k)] = T * k / (n - 1);
  return t;
}

}  // namespace paplan::core
