// Exact feasibility checks of a trajectory (SPEC §4).
//
// Input feasibility is Mueller's recursive section test: on [t1, t2], bound the mass-normalised
// thrust f = ‖s̈ + g e_z‖ and the jerk from per-axis extrema (at the section ends and at the
// roots of the next derivative), accept when f̲ ≥ f_min, f̄ ≤ f_max and j̄/f̲ ≤ ω_max (which
// bounds ‖ω‖ ≤ ‖j‖/f), reject when the thrust provably leaves [f_min, f_max], and bisect
// otherwise. A section shorter than min_section_s is indeterminable; callers treat that as
// infeasible. The test is conservative: it never accepts a trajectory that violates a limit.
#pragma once

#include "paplan/core/trajectory.h"

namespace paplan::core {

struct InputLimits {
  double f_min = 5.0;           // m/s²
  double f_max = 30.0;          // m/s²
  double w_max = 20.0;          // rad/s, bound on ‖ω‖
  double min_section_s = 0.02;  // s
};

enum class InputFeasibility { kFeasible, kInfeasible, kIndeterminable };

InputFeasibility CheckInputFeasibility(const Trajectory& traj, const InputLimits& limits);

// max over [0, T] of ‖ṡ(t)‖, exactly, from the roots of ṡ·s̈.
double MaxSpeed(const Trajectory& traj);

// min over [0, T] of z(t), exactly, from the roots of ż.
double MinHeight(const Trajectory& traj);

// The tilt limit: the angle between the thrust direction s̈ + g e_z and e_z stays ≤ tilt_max
// over [0, T]. A tilt_max of π/2 or more is no limit. With k = tan² tilt_max the test is exact:
// the thrust's z component is positive at t = 0 and the degree-6 polynomial
//   e(t) = a_x² + a_y² − k (a_z + g)²
// has max over [0, T] ≤ 0 (from the roots of ė). Where e ≤ 0 the z component can reach 0 only
// with zero thrust, so it keeps its sign; a zero-thrust instant fails input feasibility anyway.
bool WithinTiltLimit(const Trajectory& traj, double tilt_max);

// max over [0, T] of e(t) above, exactly.
double MaxTiltExcess(const Trajectory& traj, double tan2_tilt_max);

// Whether tilt_max limits anything (it is below π/2).
bool HasTiltLimit(double tilt_max);

}  // namespace paplan::core
