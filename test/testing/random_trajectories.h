// Seeded random min-jerk trajectories for property tests (hover-like starts, SPEC §10 ranges).
#pragma once

#include <random>

#include "paplan/core/trajectory.h"

namespace paplan::testing {

struct TrajectoryDraw {
  double max_speed = 3.0;   // m/s, per axis of v0
  double max_accel = 4.0;   // m/s², per axis of a0
  double max_offset = 4.0;  // m, per axis of pf − p0
  double T_min = 1.0, T_max = 4.0;
};

inline core::Trajectory RandomTrajectory(std::mt19937_64& rng, const TrajectoryDraw& d = {}) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> uT(d.T_min, d.T_max);
  const core::Vec3 p0(u(rng), u(rng), 1.0 + u(rng));
  const core::Vec3 v0 = d.max_speed * core::Vec3(u(rng), u(rng), u(rng));
  const core::Vec3 a0 = d.max_accel * core::Vec3(u(rng), u(rng), u(rng));
  const core::Vec3 pf = p0 + d.max_offset * core::Vec3(u(rng), u(rng), u(rng));
  return core::Trajectory::MinJerk(p0, v0, a0, pf, uT(rng));
}

}  // namespace paplan::testing
