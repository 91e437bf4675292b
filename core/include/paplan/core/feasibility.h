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

}  // namespace paplan::core
