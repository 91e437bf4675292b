// A RAPPIDS free-space pyramid in the camera frame of one depth image (SPEC §5).
//
// Frame: the camera frame C of the depth image (x right, y down, z forward), metres.
// Pixel convention: pixel (i, j) is centred on the image point (u, v) = (i, j) and covers
// [i - 0.5, i + 0.5) × [j - 0.5, j + 0.5); u = fx X/Z + cx as in camera.h.
//
// The pyramid has its apex at the camera centre. Its four lateral faces pass through the pixel
// *edges* of the inclusive pixel rectangle [x0, x1] × [y0, y1]: the image lines u = x0 − ½,
// u = x1 + ½, v = y0 − ½ and v = y1 + ½. Its base is the plane Z = base. A point (X, Y, Z) is
// inside when
//   left Z ≤ X ≤ right Z,  top Z ≤ Y ≤ bottom Z  and  Z ≤ base,
// where left = (x0 − ½ − cx)/fx and so on: the faces as slopes X/Z and Y/Z. The four
// "face functions" g(p) below are ≥ 0 inside and are linear in p, so along a quintic trajectory
// each one is a quintic in t (SPEC §5, "face crossings from the roots of n·s(t)").
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "paplan/core/geometry.h"
#include "paplan/core/types.h"

namespace paplan::core {

struct Pyramid {
  int x0 = 0, x1 = -1, y0 = 0, y1 = -1;  // inclusive pixel rectangle
  double base = 0.0;                     // m, depth of the base plane (may be +inf)
  // Face slopes (dimensionless): the faces are X = left Z, X = right Z, Y = top Z, Y = bottom Z.
  double left = 0.0, right = 0.0, top = 0.0, bottom = 0.0;
  // The same faces moved inwards by the lookup buffer (pixels), for FindContaining.
  double lookup_left = 0.0, lookup_right = 0.0, lookup_top = 0.0, lookup_bottom = 0.0;

  // Fills the slopes from the rectangle and the intrinsics. buffer_px >= 0 moves the lookup faces
  // inwards, so that a point on a face of this pyramid is never "found" in it again.
  void SetFaces(double fx, double fy, double cx, double cy, double buffer_px) {
    left = (x0 - 0.5 - cx) / fx;
    right = (x1 + 0.5 - cx) / fx;
    top = (y0 - 0.5 - cy) / fy;
    bottom = (y1 + 0.5 - cy) / fy;
    lookup_left = (x0 - 0.5 + buffer_px - cx) / fx;
    lookup_right = (x1 + 0.5 - buffer_px - cx) / fx;
    lookup_top = (y0 - 0.5 + buffer_px - cy) / fy;
    lookup_bottom = (y1 + 0.5 - buffer_px - cy) / fy;
  }

  // Face functions, ≥ 0 inside: 0 left, 1 right, 2 top, 3 bottom. Linear in p.
  double Face(int k, const Vec3& p) const {
    switch (k) {
      case 0: return p.x() - left * p.z();
      case 1: return right * p.z() - p.x();
      case 2: return p.y() - top * p.z();
      default: return bottom * p.z() - p.y();
    }
  }
  // The face function's coefficients (a, b, c) with g(p) = a X + b Y + c Z.
  Vec3 FaceNormal(int k) const {
    switch (k) {
      case 0: return Vec3(1.0, 0.0, -left);
      case 1: return Vec3(-1.0, 0.0, right);
      case 2: return Vec3(0.0, 1.0, -top);
      default: return Vec3(0.0, -1.0, bottom);
    }
  }

  // Inside the lateral faces and not deeper than the base (the closed pyramid).
  bool Contains(const Vec3& p) const {
    return p.z() <= base && p.x() >= left * p.z() && p.x() <= right * p.z() && p.y() >= top * p.z() &&
           p.y() <= bottom * p.z();
  }
  // Euclidean distance from q to the closed pyramid (0 inside): the least distance to its
  // lateral triangles and its base. Only facets whose plane q lies outside of can hold the
  // nearest point of a convex solid, so the others are skipped. An infinite base is cut at
  // cap_depth.
  double Distance(const Vec3& q, double cap_depth = 1e4) const {
    if (Contains(q)) return 0.0;
    const double B = std::min(base, cap_depth);
    const Vec3 o = Vec3::Zero();
    const Vec3 c0(left * B, top * B, B), c1(right * B, top * B, B), c2(right * B, bottom * B, B),
        c3(left * B, bottom * B, B);
    double d2 = std::numeric_limits<double>::infinity();
    if (Face(2, q) < 0.0) d2 = std::min(d2, PointTriangleDistance2(q, o, c0, c1));  // top
    if (Face(1, q) < 0.0) d2 = std::min(d2, PointTriangleDistance2(q, o, c1, c2));  // right
    if (Face(3, q) < 0.0) d2 = std::min(d2, PointTriangleDistance2(q, o, c2, c3));  // bottom
    if (Face(0, q) < 0.0) d2 = std::min(d2, PointTriangleDistance2(q, o, c3, c0));  // left
    if (q.z() > B) d2 = std::min({d2, PointTriangleDistance2(q, c0, c1, c2), PointTriangleDistance2(q, c0, c2, c3)});
    return std::sqrt(d2);
  }

  // Inside the buffered lateral faces, with Z ≤ base: the lookup test.
  bool ContainsWithBuffer(const Vec3& p) const {
    return p.z() <= base && p.x() >= lookup_left * p.z() && p.x() <= lookup_right * p.z() &&
           p.y() >= lookup_top * p.z() && p.y() <= lookup_bottom * p.z();
  }
};

}  // namespace paplan::core
