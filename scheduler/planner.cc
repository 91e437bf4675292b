#include "paplan/scheduler/planner.h"

#include <algorithm>
#include <iterator>

namespace paplan::scheduler {

namespace {
// A rest shorter than this has arrived: the vehicle hovers at the end point.
constexpr double kMinRestS = 1e-3;
}  // namespace

const char* ToString(StepStatus s) {
  switch (s) {
    case StepStatus::kOk: return "ok";
    case StepStatus::kNoSolution: return "no_solution";
    case StepStatus::kGoalReached: return "goal_reached";
    case StepStatus::kBraking: return "braking";
  }
  return "?";
}

Choice StopCandidate(const core::VehicleState& state, double yaw, double T) {
  Choice c;
  c.p0 = state.p;
  c.v0 = state.v;
  c.a0 = state.a;
  c.pf = state.p + 0.5 * T * state.v + T * T / 12.0 * state.a;
  c.T = T;
  c.yaw0 = yaw;
  return c;
}

namespace {

// The gentlest stop from the frame's state (the longest of kStopDurations) that passes
// feasibility and the pyramids and, with the safety net on, the Embree verification: every
// verified stop is safe on this frame, and a gentler one keeps the body rates, and so the
// VIO's blur, low (the shortest stops reach several rad/s). Perception plays no part: a stop is taken for its
// safety, so it is evaluated with k_perc = 0 (c_perc is not computed) and never pruned.
core::Expected<std::optional<Choice>> VerifiedStop(const FrameInput& in, CollisionStage& collision,
                                                   kernels::Backend backend) {
  FrameInput stop_in = in;
  stop_in.config.k_perc = 0.0;
  for (auto it = std::rbegin(kStopDurations); it != std::rend(kStopDurations); ++it) {
    const double T = *it;
    Choice spec = StopCandidate(in.state, in.yaw, T), stop;
    const auto stage = EvaluateOne(stop_in, collision, backend, spec, &stop);
    if (!stage.ok()) return stage.status();
    if (*stage != core::Stage::kEvaluated) continue;
    if (in.config.safety_net) {
      collision.PrepareVerifier();
      if (!collision.Verify(stop.trajectory())) continue;
    }
    return std::optional<Choice>(stop);
  }
  return std::optional<Choice>();
}

}  // namespace

core::Expected<StepResult> RecedingHorizonPlanner::Step(const FrameInput& in, double t_now,
                                                        CollisionStage& collision, kernels::Backend backend,
                                                        std::chrono::steady_clock::time_point start) {
  StepResult r;
  if ((in.goal - in.state.p).norm() <= in.config.goal_tolerance) {
    r.status = StepStatus::kGoalReached;
    return r;
  }

  if (incumbent_) {
    const double elapsed = t_now - incumbent_->t_start;
    const double rest_T = incumbent_->choice.T - elapsed;
    if (rest_T > kMinRestS) {
      const core::Trajectory traj = incumbent_->trajectory();
      Choice spec;
      spec.p0 = traj.Position(elapsed);
      spec.v0 = traj.Velocity(elapsed);
      spec.a0 = traj.Acceleration(elapsed);
      spec.pf = incumbent_->choice.pf;
      spec.T = rest_T;
      spec.yaw0 = in.yaw;
      spec.id = incumbent_->choice.id;
      Choice rest;
      const auto stage = EvaluateOne(in, collision, backend, spec, &rest);
      if (!stage.ok()) return stage.status();
      r.incumbent_verified = *stage == core::Stage::kEvaluated;
      r.incumbent_rest = rest;
    }
  }

  auto frame = PlanFrame(in, collision, backend, start, margin_.ms());
  if (!frame.ok()) return frame.status();
  r.frame = std::move(*frame);
  if (!DeterministicMode(in.config)) ObserveFrame(r.frame.counters);
  const bool have_candidate = r.frame.best.has_value();
  if (have_candidate && (!r.incumbent_verified || r.frame.best->c_tot < r.incumbent_rest->c_tot)) {
    incumbent_ = Incumbent{*r.frame.best, t_now};
    r.switched = true;
  } else if (!have_candidate && !r.incumbent_verified) {
    // Brake when the frame sees an obstacle on the incumbent's rest. A rest that fails only
    // because the view does not cover it was verified when it was chosen and is still free in a
    // static world: keep it (docs/scheduler.md). A vehicle at rest has nothing to brake.
    std::optional<Choice> stop;
    if (r.incumbent_rest && collision.SeesObstacle(r.incumbent_rest->trajectory())) {
      r.obstacle_seen = true;
      auto found = VerifiedStop(in, collision, backend);
      if (!found.ok()) return found.status();
      stop = *found;
    }
    if (stop) {
      incumbent_ = Incumbent{*stop, t_now};
      r.switched = true;
      r.status = StepStatus::kBraking;
    } else {
      r.status = StepStatus::kNoSolution;  // keep following the incumbent: it ends at rest
    }
  }
  return r;
}

}  // namespace paplan::scheduler
