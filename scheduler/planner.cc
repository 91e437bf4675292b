#include "paplan/scheduler/planner.h"

#include <algorithm>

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
  }
  return "?";
}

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
    r.status = StepStatus::kNoSolution;  // keep following the incumbent: it ends at rest
  }
  return r;
}

}  // namespace paplan::scheduler
