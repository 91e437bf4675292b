// Batched feasibility stages of SPEC §4 over a CandidateBatch (SPEC §8), lanes = candidates,
// float64, Highway dynamic dispatch (picked once per process, as perception_simd.h).
//
// The verdicts are exactly those of the scalar checks the scheduler runs per lane:
//   core::MaxSpeed(traj) > v_max                      → kSpeedLimit, else
//   core::CheckInputFeasibility(traj, limits) != kFeasible → kInfeasibleInput, else
//   !core::WithinTiltLimit(traj, tilt_max)            → kTiltLimit, else
//   has_floor && core::MinHeight(traj) < z_floor     → kFloor.
// The vector code only decides what it can prove with a relative margin of kDecisionMargin:
// - speed limit, tilt limit and floor: the Bernstein control points of ‖ṡ‖² (degree 8), of the
//   tilt excess a_x² + a_y² − tan² tilt_max (a_z + g)² (degree 6) and of z (degree 5) on [0, T],
//   subdivided twice, bound the polynomial from above / below (accept), and values at five times
//   are witnesses (reject);
// - input feasibility: Mueller's recursive section test (core/feasibility.h) to a depth of
//   kMaxSectionDepth bisections, with the jerk's and snap's roots in closed form, the same
//   bisection arithmetic, and the scalar recursion's order of verdicts.
// A lane whose decision falls inside a margin, or that needs deeper bisection, is handed to the
// scalar function. Hence the result equals the scalar pipeline bit for bit in the stage codes,
// and the scalar work is left only for the few borderline lanes (docs/kernels.md).
#pragma once

#include "paplan/core/candidate_batch.h"
#include "paplan/core/feasibility.h"

namespace paplan::kernels {

inline constexpr double kDecisionMargin = 1e-9;
inline constexpr int kMaxSectionDepth = 4;

struct FeasibilityLimits {
  core::InputLimits input;
  double v_max = 5.0;                      // m/s
  double tilt_max = 0.5 * core::kPi;       // rad; π/2 or more: no tilt limit
  bool has_floor = false;
  double z_floor = 0.0;  // m
};

// How many lanes each check decided in the vector code and how many went to the scalar code.
struct FeasibilityCounts {
  int speed_vector = 0, speed_scalar = 0;
  int input_vector = 0, input_scalar = 0;
  int tilt_vector = 0, tilt_scalar = 0;
  int floor_vector = 0, floor_scalar = 0;
};

// Sets the stage of every real lane that is kPending and fails a check (in the order above).
void CheckFeasibilityBatch(core::CandidateBatch* batch, const FeasibilityLimits& limits,
                           FeasibilityCounts* counts = nullptr);

}  // namespace paplan::kernels
