// Small exact distance routines shared by the pyramid builder and the Embree verifier (SPEC §5).
// Units: whatever the points are in (metres in the camera frame here). Double precision.
#pragma once

#include <algorithm>

#include "paplan/core/types.h"

namespace paplan::core {

// Squared distance from p to the segment ab.
inline double PointSegmentDistance2(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + ab * t)).squaredNorm();
}

// Squared distance from p to the triangle abc, through the closest-point regions of the
// triangle (vertex, edge or face; Ericson, Real-Time Collision Detection §5.1.5). A degenerate
// (collinear) triangle is the union of its edges.
inline double PointTriangleDistance2(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return ap.squaredNorm();
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return bp.squaredNorm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return (p - (a + ab * (d1 / (d1 - d3)))).squaredNorm();
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return cp.squaredNorm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return (p - (a + ac * (d2 / (d2 - d6)))).squaredNorm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0)
    return (p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))))).squaredNorm();
  const double sum = va + vb + vc;
  if (!(sum > 0.0))
    return std::min({PointSegmentDistance2(p, a, b), PointSegmentDistance2(p, b, c), PointSegmentDistance2(p, a, c)});
  const double v = vb / sum, w = vc / sum;
  return (p - (a + ab * v + ac * w)).squaredNorm();
}

}  // namespace paplan::core
