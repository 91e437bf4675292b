// The candidates one batch of a planning frame draws (SPEC §2, and the two extensions of
// docs/scheduler.md that change where candidates end): the end point and duration of each, from
// a CandidateSampler; the goal candidates, which end at the goal itself; and under yaw_mode
// aware the end yaw (core/yaw_policy.h). What is done with them (the trajectory, the speed-cost
// bound, the stages) is the frame planner's (scheduler/frame_planner.h).
#pragma once

#include <cstdint>

#include "paplan/core/camera.h"
#include "paplan/core/candidate_sampler.h"
#include "paplan/core/config.h"

namespace paplan::core {

// Where a frame's candidates start: the depth camera they are sampled in (at the state's pose),
// the vehicle's state and yaw (rad), and the goal (world frame).
struct DrawOrigin {
  const Camera& camera;
  const VehicleState& state;
  double yaw = 0.0;
  Vec3 goal = Vec3::Zero();
};

struct CandidateDraw {
  Vec3 pf_W = Vec3::Zero();  // end point, world frame
  double T = 0.0;            // s
  // The end yaw under yaw_mode aware (rad, AwareEndYaw's convention); NaN under the other modes.
  double yaw_end = 0.0;
};

// Draws n candidates into out[0, n).
// - End point and T: CandidateSampler(camera, state, config.sampling, position_seed,
//   goal.z()).Next(), one draw per candidate.
// - With goal_batch (the frame's first batch) and the goal within config.sampling.depth_max of
//   the state, the first min(config.goal_candidates, n) end at the goal, T evenly over
//   [T_min, T_max]. The sampler still draws for them, so every other candidate is the same with
//   and without them.
// - Under yaw_mode aware, the end yaw: facing the goal from the end point (from the state at the
//   goal itself), plus a uniform draw within ±config.yaw_spread (0 with k_perc 0: the
//   perception-agnostic planner has no reason to prefer a view) from an std::mt19937_64 seeded
//   with yaw_seed, so that the positions are those of the other modes; the turn cut to what
//   0.95 × yaw_rate_max allows in T from rest. The yaw stream is seeded only then.
void DrawCandidates(const DrawOrigin& origin, const PlannerConfig& config, std::uint64_t position_seed,
                    std::uint64_t yaw_seed, bool goal_batch, int n, CandidateDraw* out);

}  // namespace paplan::core
