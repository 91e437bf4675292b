// Independent geometric oracles for the simulator's tests: exact ray casts against the
// analytic primitives, in double precision, with no Embree involved.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "sim/world.h"

namespace paplan::testing {

// The smallest t in [0, t_max] with o + t d inside the box (the slab method); +∞ if none.
inline double RayBoxEntry(const sim::Box& b, const core::Vec3& o, const core::Vec3& d,
                          double t_max = std::numeric_limits<double>::infinity()) {
  const double inf = std::numeric_limits<double>::infinity();
  double t0 = 0.0, t1 = t_max;
  for (int i = 0; i < 3; ++i) {
    const double lo = b.center[i] - b.half[i], hi = b.center[i] + b.half[i];
    if (std::abs(d[i]) < 1e-15) {
      if (o[i] < lo || o[i] > hi) return inf;
      continue;
    }
    double a = (lo - o[i]) / d[i], c = (hi - o[i]) / d[i];
    if (a > c) std::swap(a, c);
    t0 = std::max(t0, a);
    t1 = std::min(t1, c);
  }
  return t0 <= t1 ? t0 : inf;
}

// The t > 0 at which o + t d crosses the rectangle; +∞ if it misses.
inline double RayRectangle(const sim::Plane& p, const core::Vec3& o, const core::Vec3& d) {
  const double inf = std::numeric_limits<double>::infinity();
  const core::Vec3 n = p.Normal();
  const double den = n.dot(d);
  if (std::abs(den) < 1e-12) return inf;
  const double t = n.dot(p.center - o) / den;
  if (t <= 0.0) return inf;
  const core::Vec3 q = o + t * d - p.center;
  const bool inside = std::abs(q.dot(p.u)) <= p.u.squaredNorm() && std::abs(q.dot(p.v)) <= p.v.squaredNorm();
  return inside ? t : inf;
}

}  // namespace paplan::testing
