// The frame planner's verifier (frame_planner.h), what follows the search: the second opinion
// on the colliding candidates (rescue) and the safety net, which hands over the best candidate
// the independent Embree verification passes. Internal to paplan_scheduler.
#pragma once

#include <optional>

#include "lane_runner.h"

namespace paplan::scheduler::internal {

// The second opinion (PlannerConfig::rescue_candidates): the kept colliding candidates,
// fastest to the goal first, while they could still enter the top list (c_tot ≥ c_speed, since
// c_perc ≥ 0). One that the frame's Embree mesh verifies (with its blind zone clear), or that
// the frame memory clears on its own (it leaves the view where an earlier frame saw free
// space), is scored like any candidate; its count moves
// from colliding to evaluated (or perception_degenerate). In candidate order in both modes, so
// deterministic mode stays deterministic. In budget mode (`end` given) it stops before a
// candidate that would end past the frame's budget, at the longest one so far: the second opinion
// is part of the margin, not a reason to miss the deadline.
void Rescue(const FrameInput& in, CollisionStage& collision, kernels::Backend backend, const FrameClock& clock,
            const RescueList& rescue, std::optional<FrameClock::time_point> end, TopK* top, FrameResult* result);

// The safety net: result->best becomes the first of top's candidates that the verification
// passes (with the safety net off, the first), or that the frame memory clears on its own when
// the mesh does not (counted in safety_net_rejections and memory_accepts). With no evaluated
// candidate, the starved fallbacks are taken the same way (FrameResult::starved).
void ChooseVerified(const FrameInput& in, CollisionStage& collision, const TopK& top, FrameResult* result);

}  // namespace paplan::scheduler::internal
