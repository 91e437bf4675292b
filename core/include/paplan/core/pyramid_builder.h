// Builds RAPPIDS pyramids (pyramid.h) from one depth image (SPEC §5, "Pyramids").
//
// Frame and units: the camera frame of the depth image, metres; pixels as in pyramid.h. The
// depth image has its invalid-depth policy applied already (depth_image.h): `occupied` and
// `max_range` pixels are obstacles at their policy depth, `free` pixels are +inf and never
// constrain a pyramid.
//
// Build(p) for a query point p at depth Z (the deepest point of a trajectory section):
//   1. Seed: the "core" rectangle, the pixels that must stay inside so that p lies inside the
//      faces moved in by the lookup buffer b (pyramid.h). Every core pixel must be at depth
//      ≥ Z + r, and the core must lie in the field-of-view window (below).
//   2. Grow the rectangle one column or row at a time, right, top, left, bottom in turn (a
//      spiral), while every pixel of the new column or row is at depth ≥ Z + r and the
//      rectangle stays in the window. d_min is the least depth inside.
//   3. Shrink by the planning radius: every pixel outside the rectangle with depth < base + r
//      (one that could be within r of the pyramid) must end up at least r from it. The test
//      for a pixel q at depth d, deprojected at its centre: first the clearance k(d) = r N_max/d
//      pixels from one face (a pixel at column u_q is at distance d (u_q − e)/N(e) from the
//      face through the pixel edge e, N(e) = √(fx² + (e − cx)²), and N_max is the largest N over
//      the window); failing that, the exact Euclidean distance from q to the pyramid (its four
//      lateral triangles and its base), which also clears pixels beside a corner or just
//      below the base. An unseparated pixel moves one face (of at most four candidates) by the
//      least amount that separates it (a binary search between the face's position and the
//      k(d) clearance, which always separates, or the furthest position the core allows when
//      k(d) would pass it and that position clears the pixel exactly), choosing the move that
//      keeps the core inside and keeps the largest area; if none can, this attempt fails. Faces only move inwards,
//      so a pixel once separated stays separated and one pass is enough. The side bands are
//      scanned before the corners, outwards from the rectangle. (RAPPIDS assigns
//      `rightEdgeShrunk = bottomShrinkTemp` in one branch of this step; here every move
//      writes its own face.)
//   4. The base. First attempt as RAPPIDS: base = d_min − r. If the shrink fails, a second
//      attempt uses the shallowest useful base, Z: fewer pixels are close enough to matter.
//      Either way base ≥ Z and every pixel inside is at depth ≥ base + r.
//
// Out-of-view rule: the space outside the field of view at depth ≥ min_check_depth l is
// occupied. Its left part {Z ≥ l, u ≤ −½} is at distance ≥ l (e + ½)/N(e) from the half-space
// inside a left face through the pixel edge e (the bound is tight at the wall's near edge), so
// a face is allowed only where that distance is ≥ r; likewise for the other three sides. The
// allowed face positions form the window [window_x0, window_x1] × [window_y0, window_y1] of
// pixel bounds. With the SPEC §10 defaults (r = 0.46 m, l = 1 m) the window of a 640×480,
// f = 585 camera is empty vertically: no trajectory that reaches 1 m depth can then be free.
//
// Thread safety: Build is const, allocation-free and may be called from many threads at once.
#pragma once

#include <vector>

#include "paplan/core/camera.h"
#include "paplan/core/depth_image.h"
#include "paplan/core/pyramid.h"

namespace paplan::core {

struct PyramidParams {
  double radius = 0.46;           // r, m: the planning radius
  double min_check_depth = 1.0;   // l, m
  double lookup_buffer_px = 1.0;  // b, px, >= 0.5: see pyramid.h
};

class PyramidBuilder {
 public:
  // depth and camera must agree in size (the caller checks); the image is copied.
  PyramidBuilder(const DepthImage& depth, const Camera& camera, const PyramidParams& params);

  // A pyramid for the query point p (camera frame, p.z() > 0) that contains p inside its
  // buffered faces and has base ≥ p.z(). False when the seed or the shrink step fails.
  bool Build(const Vec3& p, Pyramid* out) const;

  // False when no pyramid this builder can make contains p, however it is seeded: p is outside
  // the window's cone, or every pixel that p projects onto (one, or two to four on pixel edges)
  // is shallower than p.z() + r. A cheap necessary condition, used to reject early.
  bool MayContain(const Vec3& p) const;

  // The field-of-view window of allowed rectangle bounds (inclusive); empty if x0 > x1 or y0 > y1.
  int window_x0() const { return win_x0_; }
  int window_x1() const { return win_x1_; }
  int window_y0() const { return win_y0_; }
  int window_y1() const { return win_y1_; }
  bool window_empty() const { return win_x0_ > win_x1_ || win_y0_ > win_y1_; }
  // k(d) = clearance_x() / d: the horizontal clearance in pixels for a pixel at depth d.
  double clearance_x() const { return kx_num_; }
  double clearance_y() const { return ky_num_; }
  const PyramidParams& params() const { return params_; }
  const Camera& camera() const { return camera_; }
  int width() const { return w_; }
  int height() const { return h_; }
  float depth(int u, int v) const { return depth_[static_cast<std::size_t>(v) * w_ + u]; }

 private:
  static constexpr int kBlock = 8;  // side of the min-depth blocks that let the shrink skip pixels

  struct Rect {
    int x0, x1, y0, y1;
  };
  struct Core {
    int x0_max, x1_min, y0_max, y1_min;  // x0 <= x0_max, x1 >= x1_min, ...
  };
  // The pyramid of a rectangle and base, with what the exact clearance test needs.
  struct Shape {
    Rect rect;
    Pyramid P;
    Vec3 n[5];          // unit inward normals: left, right, top, bottom, base
    double cos[5][5];   // their dot products
  };
  Shape MakeShape(const Rect& rect, double base) const;
  // The shrink step for one base: pixels shallower than base + r must end up r away.
  bool Shrink(const Rect& grown, double base, const Core& core, Rect* r) const;
  // Separates one pixel from the pyramid by moving a face of *r (and *current, its shape);
  // false if no face can move.
  bool Separate(int xq, int yq, double d, double base, const Core& core, Rect* r, Shape* current) const;
  // Exact: the deprojected pixel q is at least r from the shape's pyramid.
  bool Clear(const Shape& shape, const Vec3& q) const;
  // Applies Separate to every pixel of [x0, x1] × [y0, y1] shallower than `below`, in the given
  // scan direction (dx, dy = ±1), skipping blocks that are all at least that deep.
  bool ShrinkRegion(int x0, int x1, int y0, int y1, int dx, int dy, float below, double base,
                    const Core& core, Rect* r, Shape* current) const;
  float BlockMin(int bx, int by) const { return block_min_[static_cast<std::size_t>(by) * bw_ + bx]; }

  Camera camera_;
  PyramidParams params_;
  int w_ = 0, h_ = 0;
  std::vector<float> depth_;      // row-major, metres, +inf for free
  int bw_ = 0, bh_ = 0;           // blocks per row / column
  std::vector<float> block_min_;  // least depth of each kBlock × kBlock block
  float image_min_ = 0.0f;        // least depth of the image
  int win_x0_ = 0, win_x1_ = -1, win_y0_ = 0, win_y1_ = -1;
  double kx_num_ = 0.0, ky_num_ = 0.0;  // r N_max, px·m
};

}  // namespace paplan::core
