#include "paplan/core/pyramid_builder.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "paplan/core/check.h"

namespace paplan::core {

namespace {

// Distance-to-face normaliser N(e) = √(f² + (e − c)²) for a face through the image line at e.
double FaceNorm(double f, double c, double e) { return std::sqrt(f * f + (e - c) * (e - c)); }

}  // namespace

PyramidBuilder::PyramidBuilder(const DepthImage& depth, const Camera& camera, const PyramidParams& params)
    : camera_(camera), params_(params), w_(depth.width()), h_(depth.height()) {
  PAPLAN_DCHECK(params.lookup_buffer_px >= 0.5);
  depth_.assign(depth.data(), depth.data() + static_cast<std::size_t>(w_) * h_);
  bw_ = (w_ + kBlock - 1) / kBlock;
  bh_ = (h_ + kBlock - 1) / kBlock;
  block_min_.assign(static_cast<std::size_t>(bw_) * bh_, std::numeric_limits<float>::infinity());
  image_min_ = std::numeric_limits<float>::infinity();
  for (int v = 0; v < h_; ++v) {
    for (int u = 0; u < w_; ++u) {
      const float d = depth_[static_cast<std::size_t>(v) * w_ + u];
      float& b = block_min_[static_cast<std::size_t>(v / kBlock) * bw_ + u / kBlock];
      b = std::min(b, d);
      image_min_ = std::min(image_min_, d);
    }
  }

  // The field-of-view window (header): scan from the far side so that every bound inside the
  // window satisfies the wall condition, not only its end.
  const double r = params.radius, l = params.min_check_depth;
  const double fx = camera.fx, fy = camera.fy, cx = camera.cx, cy = camera.cy;
  auto left_ok = [&](int x0) { return l * x0 >= r * FaceNorm(fx, cx, x0 - 0.5); };
  auto right_ok = [&](int x1) { return l * (w_ - 1 - x1) >= r * FaceNorm(fx, cx, x1 + 0.5); };
  auto top_ok = [&](int y0) { return l * y0 >= r * FaceNorm(fy, cy, y0 - 0.5); };
  auto bottom_ok = [&](int y1) { return l * (h_ - 1 - y1) >= r * FaceNorm(fy, cy, y1 + 0.5); };
  win_x0_ = w_;
  while (win_x0_ > 0 && left_ok(win_x0_ - 1)) --win_x0_;
  win_x1_ = -1;
  while (win_x1_ < w_ - 1 && right_ok(win_x1_ + 1)) ++win_x1_;
  win_y0_ = h_;
  while (win_y0_ > 0 && top_ok(win_y0_ - 1)) --win_y0_;
  win_y1_ = -1;
  while (win_y1_ < h_ - 1 && bottom_ok(win_y1_ + 1)) ++win_y1_;

  double nx = fx, ny = fy;
  if (!window_empty()) {
    nx = std::max(FaceNorm(fx, cx, win_x0_ - 0.5), FaceNorm(fx, cx, win_x1_ + 0.5));
    ny = std::max(FaceNorm(fy, cy, win_y0_ - 0.5), FaceNorm(fy, cy, win_y1_ + 0.5));
  }
  kx_num_ = r * nx;
  ky_num_ = r * ny;
}

PyramidBuilder::Shape PyramidBuilder::MakeShape(const Rect& rect, double base) const {
  Shape sh;
  sh.rect = rect;
  sh.P.x0 = rect.x0;
  sh.P.x1 = rect.x1;
  sh.P.y0 = rect.y0;
  sh.P.y1 = rect.y1;
  sh.P.base = base;
  sh.P.SetFaces(camera_.fx, camera_.fy, camera_.cx, camera_.cy, 0.5);
  for (int k = 0; k < 4; ++k) sh.n[k] = sh.P.FaceNormal(k).normalized();
  sh.n[4] = Vec3(0.0, 0.0, -1.0);  // the base, Z ≤ base
  for (int a = 0; a < 5; ++a)
    for (int b = 0; b < 5; ++b) sh.cos[a][b] = sh.n[a].dot(sh.n[b]);
  return sh;
}

namespace {

// Distance from a point to the wedge {s_a ≥ 0} ∩ {s_b ≥ 0}, given its signed distances s_a,
// s_b < 0 to the two planes and the cosine c of their unit normals: the foot on one plane if it
// satisfies the other, else the line where the planes meet.
double WedgeDistance(double a, double b, double c) {
  if (b - a * c >= 0.0) return -a;
  if (a - b * c >= 0.0) return -b;
  return std::sqrt(std::max(0.0, (a * a + b * b - 2.0 * a * b * c) / std::max(1e-300, 1.0 - c * c)));
}

}  // namespace

bool PyramidBuilder::Clear(const Shape& sh, const Vec3& q) const {
  const double r = params_.radius;
  // Signed distances to the four face planes and the base plane (positive inside). Each plane,
  // and each wedge of two planes, contains the pyramid, so the distance to any of them bounds
  // the distance to the pyramid from below; the exact one is needed only when none reaches r.
  double s[5];
  int out[5], n_out = 0;
  for (int k = 0; k < 4; ++k) s[k] = sh.n[k].dot(q);
  s[4] = sh.P.base - q.z();
  for (int k = 0; k < 5; ++k) {
    if (-s[k] >= r) return true;
    if (s[k] < 0.0) out[n_out++] = k;
  }
  for (int x = 0; x < n_out; ++x)
    for (int y = x + 1; y < n_out; ++y)
      if (WedgeDistance(s[out[x]], s[out[y]], sh.cos[out[x]][out[y]]) >= r) return true;
  return sh.P.Distance(q) >= r;
}

bool PyramidBuilder::Separate(int xq, int yq, double d, double base, const Core& core, Rect* r,
                              Shape* current) const {
  const double kx = kx_num_ / d, ky = ky_num_ / d;
  if (xq - (r->x1 + 0.5) >= kx || (r->x0 - 0.5) - xq >= kx || yq - (r->y1 + 0.5) >= ky ||
      (r->y0 - 0.5) - yq >= ky)
    return true;
  const Vec3 q = camera_.Deproject(xq, yq, d);
  if (Clear(*current, q)) return true;
  // Candidate moves: for each face, the k(d) clearance always separates q (it puts q r outside
  // that face's plane); a binary search finds the least move that clears q exactly.
  long long best = -1;
  Rect chosen = *r;
  auto consider = [&](const Rect& t) {
    const long long area = static_cast<long long>(t.x1 - t.x0 + 1) * (t.y1 - t.y0 + 1);
    if (area > best) {
      best = area;
      chosen = t;
    }
  };
  // The least move of one bound that clears q, by bisection between its position now (not
  // clear) and the k(d) target (clear). Left and top bounds move up, right and bottom down.
  auto search = [&](int Rect::*field, int target) {
    Rect t = *r;
    int stuck = t.*field, clear = target;
    while (std::abs(clear - stuck) > 1) {
      const int mid = stuck + (clear - stuck) / 2;
      t.*field = mid;
      (Clear(MakeShape(t, base), q) ? clear : stuck) = mid;
    }
    t.*field = clear;
    consider(t);
  };
  // The k(d) target may pass the core (N_max over-estimates the face's N); then the furthest
  // move the core allows is tried, and used if it clears q exactly.
  auto candidate = [&](int Rect::*field, double target, int limit, bool up) {
    const int now = (*r).*field;
    int t = static_cast<int>(up ? std::min(target, static_cast<double>(limit)) : std::max(target, static_cast<double>(limit)));
    if (up ? t <= now : t >= now) return;  // the core allows no move towards q
    if (up ? target > limit : target < limit) {
      Rect at = *r;
      at.*field = t;
      if (!Clear(MakeShape(at, base), q)) return;
    }
    search(field, t);
  };
  candidate(&Rect::x1, std::floor(xq - kx - 0.5), core.x1_min, false);
  candidate(&Rect::x0, std::ceil(xq + kx + 0.5), core.x0_max, true);
  candidate(&Rect::y1, std::floor(yq - ky - 0.5), core.y1_min, false);
  candidate(&Rect::y0, std::ceil(yq + ky + 0.5), core.y0_max, true);
  if (best < 0) return false;
  *r = chosen;
  *current = MakeShape(chosen, base);
  return true;
}

bool PyramidBuilder::ShrinkRegion(int x0, int x1, int y0, int y1, int dx, int dy, float below, double base,
                                  const Core& core, Rect* r, Shape* current) const {
  x0 = std::max(x0, 0);
  y0 = std::max(y0, 0);
  x1 = std::min(x1, w_ - 1);
  y1 = std::min(y1, h_ - 1);
  if (x0 > x1 || y0 > y1) return true;
  const int bx0 = x0 / kBlock, bx1 = x1 / kBlock, by0 = y0 / kBlock, by1 = y1 / kBlock;
  const int nbx = bx1 - bx0 + 1, nby = by1 - by0 + 1;
  for (int i = 0; i < nbx; ++i) {
    const int bx = dx > 0 ? bx0 + i : bx1 - i;
    for (int j = 0; j < nby; ++j) {
      const int by = dy > 0 ? by0 + j : by1 - j;
      const float bmin = BlockMin(bx, by);
      if (!(bmin < below)) continue;
      // Every pixel of the block is at least as deep as bmin, so a block that lies wholly beyond
      // k(bmin) of the current rectangle on one side is separated already.
      const int px0 = std::max(x0, bx * kBlock), px1 = std::min(x1, bx * kBlock + kBlock - 1);
      const int py0 = std::max(y0, by * kBlock), py1 = std::min(y1, by * kBlock + kBlock - 1);
      const double kx = kx_num_ / bmin, ky = ky_num_ / bmin;
      if (px0 - (r->x1 + 0.5) >= kx || (r->x0 - 0.5) - px1 >= kx || py0 - (r->y1 + 0.5) >= ky ||
          (r->y0 - 0.5) - py1 >= ky)
        continue;
      const int nx = px1 - px0 + 1, ny = py1 - py0 + 1;
      for (int a = 0; a < nx; ++a) {
        const int x = dx > 0 ? px0 + a : px1 - a;
        for (int b = 0; b < ny; ++b) {
          const int y = dy > 0 ? py0 + b : py1 - b;
          const float d = depth_[static_cast<std::size_t>(y) * w_ + x];
          if (d < below && !Separate(x, y, d, base, core, r, current)) return false;
        }
      }
    }
  }
  return true;
}

bool PyramidBuilder::Shrink(const Rect& grown, double base, const Core& core, Rect* rc) const {
  *rc = grown;
  // The smallest float >= base + r: a pixel at least that deep is r beyond the base.
  float below = static_cast<float>(base + params_.radius);
  if (static_cast<double>(below) < base + params_.radius) below = std::nextafter(below, std::numeric_limits<float>::infinity());
  if (!(image_min_ < below)) return true;
  // Pixels farther than k(image_min) from the rectangle can never be too close: that bounds the scan.
  const int kx = static_cast<int>(std::ceil(kx_num_ / image_min_)) + 1;
  const int ky = static_cast<int>(std::ceil(ky_num_ / image_min_)) + 1;
  const int gx0 = grown.x0, gx1 = grown.x1, gy0 = grown.y0, gy1 = grown.y1;
  Shape current = MakeShape(grown, base);
  return ShrinkRegion(gx1 + 1, gx1 + kx, gy0, gy1, +1, +1, below, base, core, rc, &current) &&  // right band
         ShrinkRegion(gx0 - kx, gx0 - 1, gy0, gy1, -1, +1, below, base, core, rc, &current) &&  // left band
         ShrinkRegion(gx0, gx1, gy0 - ky, gy0 - 1, +1, -1, below, base, core, rc, &current) &&  // top band
         ShrinkRegion(gx0, gx1, gy1 + 1, gy1 + ky, +1, +1, below, base, core, rc, &current) &&  // bottom band
         ShrinkRegion(gx1 + 1, gx1 + kx, gy0 - ky, gy0 - 1, +1, -1, below, base, core, rc, &current) &&  // corners
         ShrinkRegion(gx1 + 1, gx1 + kx, gy1 + 1, gy1 + ky, +1, +1, below, base, core, rc, &current) &&
         ShrinkRegion(gx0 - kx, gx0 - 1, gy0 - ky, gy0 - 1, -1, -1, below, base, core, rc, &current) &&
         ShrinkRegion(gx0 - kx, gx0 - 1, gy1 + 1, gy1 + ky, -1, +1, below, base, core, rc, &current);
}

bool PyramidBuilder::MayContain(const Vec3& p) const {
  if (window_empty() || !(p.z() > 0.0)) return false;
  const double u = camera_.fx * p.x() / p.z() + camera_.cx, v = camera_.fy * p.y() / p.z() + camera_.cy;
  if (!(u >= win_x0_ - 0.5 && u <= win_x1_ + 0.5 && v >= win_y0_ - 0.5 && v <= win_y1_ + 0.5)) return false;
  // Pixel i covers [i − ½, i + ½]: the pixels that (u, v) touches.
  const int i0 = std::max(0, static_cast<int>(std::ceil(u - 0.5))), i1 = std::min(w_ - 1, static_cast<int>(std::floor(u + 0.5)));
  const int j0 = std::max(0, static_cast<int>(std::ceil(v - 0.5))), j1 = std::min(h_ - 1, static_cast<int>(std::floor(v + 0.5)));
  const double need = p.z() + params_.radius;
  for (int j = j0; j <= j1; ++j)
    for (int i = i0; i <= i1; ++i)
      if (depth_[static_cast<std::size_t>(j) * w_ + i] >= need) return true;
  return false;
}

bool PyramidBuilder::Build(const Vec3& p, Pyramid* out) const {
  if (window_empty() || !(p.z() > 0.0)) return false;
  const double fx = camera_.fx, fy = camera_.fy, cx = camera_.cx, cy = camera_.cy;
  const double u = fx * p.x() / p.z() + cx, v = fy * p.y() / p.z() + cy;
  const double b = params_.lookup_buffer_px, r = params_.radius;
  if (!(std::fabs(u) < 1e7 && std::fabs(v) < 1e7)) return false;
  // 1. The core: p inside the buffered faces means x0 − ½ + b ≤ u ≤ x1 + ½ − b.
  Core core;
  core.x0_max = static_cast<int>(std::floor(u + 0.5 - b));
  core.x1_min = static_cast<int>(std::ceil(u - 0.5 + b));
  core.y0_max = static_cast<int>(std::floor(v + 0.5 - b));
  core.y1_min = static_cast<int>(std::ceil(v - 0.5 + b));
  if (core.x0_max < win_x0_ || core.x1_min > win_x1_ || core.y0_max < win_y0_ || core.y1_min > win_y1_)
    return false;
  const double need = p.z() + r;  // every pixel inside must be at least this deep
  Rect rc{core.x0_max, core.x1_min, core.y0_max, core.y1_min};
  float d_min = std::numeric_limits<float>::infinity();
  for (int y = rc.y0; y <= rc.y1; ++y) {
    for (int x = rc.x0; x <= rc.x1; ++x) {
      const float d = depth_[static_cast<std::size_t>(y) * w_ + x];
      if (!(d >= need)) return false;
      d_min = std::min(d_min, d);
    }
  }

  // 2. Spiral growth. A column or row joins only when all of it is deep enough.
  auto column = [&](int x, float* m) {
    float lo = std::numeric_limits<float>::infinity();
    for (int y = rc.y0; y <= rc.y1; ++y) {
      const float d = depth_[static_cast<std::size_t>(y) * w_ + x];
      if (!(d >= need)) return false;
      lo = std::min(lo, d);
    }
    *m = std::min(*m, lo);
    return true;
  };
  auto row = [&](int y, float* m) {
    const float* line = depth_.data() + static_cast<std::size_t>(y) * w_;
    float lo = std::numeric_limits<float>::infinity();
    for (int x = rc.x0; x <= rc.x1; ++x) {
      if (!(line[x] >= need)) return false;
      lo = std::min(lo, line[x]);
    }
    *m = std::min(*m, lo);
    return true;
  };
  bool grow_r = true, grow_t = true, grow_l = true, grow_b = true;
  while (grow_r || grow_t || grow_l || grow_b) {
    if (grow_r) {
      if (rc.x1 < win_x1_ && column(rc.x1 + 1, &d_min)) ++rc.x1;
      else grow_r = false;
    }
    if (grow_t) {
      if (rc.y0 > win_y0_ && row(rc.y0 - 1, &d_min)) --rc.y0;
      else grow_t = false;
    }
    if (grow_l) {
      if (rc.x0 > win_x0_ && column(rc.x0 - 1, &d_min)) --rc.x0;
      else grow_l = false;
    }
    if (grow_b) {
      if (rc.y1 < win_y1_ && row(rc.y1 + 1, &d_min)) ++rc.y1;
      else grow_b = false;
    }
  }

  // 3–4. Shrink, first under RAPPIDS's base d_min − r, then under the shallowest base p.z().
  // d_min >= p.z() + r was tested in double; max() only absorbs the rounding of the subtraction.
  const Rect grown = rc;
  double base = std::max(static_cast<double>(d_min) - r, p.z());
  if (!Shrink(grown, base, core, &rc)) {
    if (!(base > p.z())) return false;
    base = p.z();
    if (!Shrink(grown, base, core, &rc)) return false;
  }
  out->x0 = rc.x0;
  out->x1 = rc.x1;
  out->y0 = rc.y0;
  out->y1 = rc.y1;
  out->base = base;
  out->SetFaces(fx, fy, cx, cy, b);
  return true;
}

}  // namespace paplan::core
