#include "paplan/scheduler/planner.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <utility>

namespace paplan::scheduler {

namespace {
using core::kPi;
// The way out's climb, m (WayOut).
constexpr double kWayOutClimb = 0.6;
// The way out's smallest turn in place, rad (20°): a smaller one does not change the view.
constexpr double kWayOutMinTurn = 0.35;
// A rest shorter than this has arrived: the vehicle hovers at the end point.
constexpr double kMinRestS = 1e-3;
}  // namespace

const char* ToString(StepStatus s) {
  switch (s) {
    case StepStatus::kOk: return "ok";
    case StepStatus::kNoSolution: return "no_solution";
    case StepStatus::kGoalReached: return "goal_reached";
    case StepStatus::kBraking: return "braking";
    case StepStatus::kRejected: return "rejected";
    case StepStatus::kHolding: return "holding";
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

// The collision verdict for what the search does not produce (the incumbent's rest, the stops):
// the frame's pyramids with the blind zone cleared by the memory, or, for a trajectory the
// current view does not hold, the memory alone (docs/safety.md, "Safety of the receding
// horizon"). Verify: the Embree mesh, or the memory again for what the mesh cannot see.
class CheckedOrRemembered final : public CollisionStage {
 public:
  explicit CheckedOrRemembered(CollisionStage& frame) : frame_(frame) {}
  bool IsFree(const core::Trajectory& traj, std::uint64_t tag) override {
    remembered_ = false;
    if (frame_.IsFree(traj, tag)) return true;
    remembered_ = frame_.RememberedFree(traj);
    return remembered_;
  }
  bool Verify(const core::Trajectory& traj) override {
    return remembered_ || frame_.Verify(traj) || frame_.RememberedFree(traj);
  }
  double PrepareVerifier() override { return frame_.PrepareVerifier(); }
  bool SeesObstacleAt(const core::Vec3& p_W, double r) override { return frame_.SeesObstacleAt(p_W, r); }
  long long pyramids() const override { return frame_.pyramids(); }
  // The last IsFree passed on the memory alone.
  bool remembered() const { return remembered_; }

 private:
  CollisionStage& frame_;
  bool remembered_ = false;
};

// A trajectory of the frame starts at the frame's yaw state (under yaw_mode aware, its rate and
// acceleration are the incumbent's: Step).
void StartYaw(const FrameInput& in, Choice* c) {
  c->yaw0 = in.yaw;
}

// The first of `specs` that passes feasibility and the collision check (CheckedOrRemembered)
// and, with the safety net on, the verification. Perception plays no part: these are taken for
// their safety, evaluated with k_perc = 0 (c_perc is not computed) and never pruned. Except
// where `keep_view` (when given) marks a spec: that one is evaluated with the frame's k_perc,
// so that with k_perc > 0 it is not taken when some pose along it sees fewer than
// min_visible_features (perception-degenerate: a turn in place towards a blank view loses the
// VIO).
// engine: the frame's perception engine (EvaluateOne).
core::Expected<std::optional<Choice>> FirstCleared(const FrameInput& in, CollisionStage& frame,
                                                   kernels::Backend backend, const std::vector<Choice>& specs,
                                                   FrameEngine* engine, std::size_t* index = nullptr,
                                                   const std::vector<bool>* keep_view = nullptr) {
  CheckedOrRemembered collision(frame);
  FrameInput safe_in = in;
  safe_in.config.k_perc = 0.0;
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const Choice& spec = specs[i];
    Choice c;
    const bool view = keep_view && (*keep_view)[i];
    const auto stage = EvaluateOne(view ? in : safe_in, collision, backend, spec, &c, engine);
    if (!stage.ok()) return stage.status();
    if (*stage != core::Stage::kEvaluated) continue;
    if (in.config.safety_net) {
      collision.PrepareVerifier();
      if (!collision.Verify(c.trajectory())) continue;
    }
    if (index) *index = i;
    return std::optional<Choice>(c);
  }
  return std::optional<Choice>();
}

// The gentlest cleared stop from the frame's state, the longest of kStopDurations first:
// every cleared stop is safe on this frame, and a gentler one keeps the body rates, and so the
// VIO's blur, low (the shortest stops reach several rad/s).
core::Expected<std::optional<Choice>> VerifiedStop(const FrameInput& in, CollisionStage& frame,
                                                   kernels::Backend backend) {
  std::vector<Choice> specs;
  for (auto it = std::rbegin(kStopDurations); it != std::rend(kStopDurations); ++it) {
    specs.push_back(StopCandidate(in.state, in.yaw.angle, *it));
    StartYaw(in, &specs.back());  // aware: the yaw stops too (its end left free)
  }
  return FirstCleared(in, frame, backend, specs, nullptr);  // k_perc 0: no engine
}

// The way out of a dead end: from (near) rest, trajectories that back off from the goal's
// direction (diagonally, then straight) or step aside, 1.5 m then 0.8 m, then go back along the
// flown path (to a cleared ball's centre), then climb (0.6 m, then 0.3 m: straight up, or
// backing off diagonally), each cleared like a stop (what lies behind or beside the camera by
// the frame memory). When the yaw is a decision variable (yaw_mode aware), turning in place
// comes first: 60°, 120° and 180° to either side of the goal's direction, the side that turns
// least first, each a stop of its own duration (its end point that of StopCandidate, at the yaw
// rate limit), so the camera looks elsewhere from where the vehicle rests; a turn is not taken
// if it turns the features out of view (FirstCleared's keep_view).
//
// Each way out has a key (its kind: which turn, which move); one whose key is in `taken` (taken
// from this place before) is left out, so that a vehicle that rests at the same dead end again
// tries the next way out instead of the same one. *kind is the key of the one returned.
core::Expected<std::optional<Choice>> WayOut(const FrameInput& in, CollisionStage& frame, kernels::Backend backend,
                                             FrameEngine* engine, const std::vector<int>& taken, int* kind) {
  core::Vec3 ahead = in.goal - in.state.p;
  ahead.z() = 0.0;
  if (ahead.norm() < 1e-6) return std::optional<Choice>();
  ahead.normalize();
  const core::Vec3 left(-ahead.y(), ahead.x(), 0.0);
  const core::Vec3 directions[] = {(-ahead + left).normalized(), (-ahead - left).normalized(), -ahead, left, -left};
  std::vector<Choice> specs;
  std::vector<int> keys;
  std::vector<bool> turns;  // the turns in place keep enough features in view (FirstCleared)
  int key = 0;              // the key of the next way out
  const auto add_keyed = [&](const Choice& spec, int k) {
    if (std::find(taken.begin(), taken.end(), k) != taken.end()) return;
    specs.push_back(spec);
    keys.push_back(k);
    turns.push_back(std::isfinite(spec.yaw_end));
  };
  const auto add = [&](const Choice& spec) { add_keyed(spec, key++); };
  if (in.config.yaw_mode == core::YawMode::kAware) {
    const double to_goal = std::atan2(ahead.y(), ahead.x());
    for (const double turn : {kPi / 3.0, 2.0 * kPi / 3.0, kPi}) {
      // Keyed by the side of the goal's direction, whichever is tried first.
      std::pair<double, int> ends[] = {{core::AwareEndYaw(in.yaw.angle, to_goal + turn), key},
                                       {core::AwareEndYaw(in.yaw.angle, to_goal - turn), key + 1}};
      key += 2;
      if (std::fabs(ends[1].first - in.yaw.angle) < std::fabs(ends[0].first - in.yaw.angle)) std::swap(ends[0], ends[1]);
      for (const auto& [end, end_key] : ends) {
        const double delta = std::fabs(end - in.yaw.angle);
        // Already looking there (the last way out turned this way): the view would not change.
        if (delta < kWayOutMinTurn) continue;
        // 5 % under the limit, so that the feasibility check's strict bound passes.
        const double T = std::max(1.0, core::kYawBlendPeakRate * delta / (0.95 * in.config.yaw_rate_max));
        Choice spec = StopCandidate(in.state, in.yaw.angle, T);
        StartYaw(in, &spec);
        spec.yaw_end = end;
        add_keyed(spec, end_key);
      }
    }
  }
  const auto move = [&](const core::Vec3& displacement) {
    Choice spec;
    spec.p0 = in.state.p;
    spec.v0 = in.state.v;
    spec.a0 = in.state.a;
    spec.pf = in.state.p + displacement;
    spec.T = 2.0 * std::sqrt(displacement.norm());  // gentle: peak speed ≈ 1.9 d / T
    StartYaw(in, &spec);
    add(spec);
  };
  for (const double distance : {1.5, 0.8})
    for (const core::Vec3& d : directions) move(distance * d);
  // Then back along the flown path: to the centre of a cleared ball (core/frame_memory.h) about
  // 1.5, 1 or 0.6 m away, the one farthest from the goal of those within 0.2 m of that distance.
  // Where the path came in straight, the cleared balls hold the whole way back.
  const std::vector<core::Vec3> centres = frame.memory() ? frame.memory()->ClearedCentres() : std::vector<core::Vec3>();
  for (const double distance : {1.5, 1.0, 0.6}) {
    const core::Vec3* back = nullptr;
    for (const core::Vec3& c : centres)
      if (std::fabs((c - in.state.p).norm() - distance) <= 0.2 &&
          (!back || (c - in.goal).norm() > (*back - in.goal).norm()))
        back = &c;
    if (back)
      move(*back - in.state.p);
    else
      ++key;
  }
  // Then climbing: straight up, then backing off diagonally while climbing. The frames that saw
  // the space behind a vehicle were often taken higher on the way in, and a view from above
  // holds what one at the vehicle's height cannot (the vertical field of view is narrow).
  const core::Vec3 up = core::Vec3::UnitZ();
  for (const double rise : {kWayOutClimb, 0.5 * kWayOutClimb}) {
    move(rise * up);
    for (int i = 0; i < 3; ++i) move(0.8 * directions[i] + rise * up);
  }
  std::size_t index = 0;
  auto out = FirstCleared(in, frame, backend, specs, engine, &index, &turns);
  if (out.ok() && *out) *kind = keys[index];
  return out;
}

}  // namespace

// Step's rules, in order (docs/scheduler.md, "Receding horizon"): 1 the goal; 2 the
// incumbent's rest re-checked (RecheckRest); 3 the held stop (VerifiedStop); 4 the frame planned
// and the better of it and the rest kept (Adopt); 5–6 nothing left to fly: brake or keep
// (BrakeOrKeep); 7 at rest with nothing: a way out (TakeWayOut).
core::Expected<StepResult> RecedingHorizonPlanner::Step(const FrameInput& frame_in, double t_now,
                                                        CollisionStage& collision, kernels::Backend backend,
                                                        std::optional<FrameClock::time_point> start_at,
                                                        const FrameControl& control) {
  const FrameClock::time_point start = start_at ? *start_at : control.frame_clock().now();
  StepResult r;
  if ((frame_in.goal - frame_in.state.p).norm() <= frame_in.config.goal_tolerance) {
    r.status = StepStatus::kGoalReached;
    return r;
  }
  const std::optional<core::YawProfile> incumbent_yaw = IncumbentYaw(frame_in);
  std::optional<FrameInput> adjusted;
  const FrameInput& in = WithIncumbentState(frame_in, t_now, incumbent_yaw, &adjusted);

  // One perception engine for the single candidates of this frame (the rest, the ways out).
  FrameEngine engine;
  if (const core::Status s = RecheckRest(in, t_now, incumbent_yaw, collision, backend, &engine, &r); !s.ok())
    return s;

  // The way to stop, held every frame: from the current state, verified on this frame and the
  // memory. Found before the search, inside the frame's time.
  auto stop = VerifiedStop(in, collision, backend);
  if (!stop.ok()) return stop.status();
  r.stop = *stop;

  auto frame = PlanFrame(in, collision, backend, start, margin_.ms(), control);
  if (!frame.ok()) return frame.status();
  r.frame = std::move(*frame);
  if (!DeterministicMode(in.config)) ObserveFrame(r.frame.counters);
  if (Adopt(in, t_now, &r)) return r;
  BrakeOrKeep(in, t_now, collision, &r);
  if (const core::Status s = TakeWayOut(in, t_now, collision, backend, &engine, &r); !s.ok()) return s;
  return r;
}

std::optional<core::YawProfile> RecedingHorizonPlanner::IncumbentYaw(const FrameInput& in) const {
  if (in.config.yaw_mode != core::YawMode::kAware || !incumbent_) return std::nullopt;
  return incumbent_->choice.yaw(in.config.yaw_policy(in.goal));
}

const FrameInput& RecedingHorizonPlanner::WithIncumbentState(const FrameInput& frame_in, double t_now,
                                                             const std::optional<core::YawProfile>& incumbent_yaw,
                                                             std::optional<FrameInput>* adjusted) const {
  // Under yaw_mode aware every trajectory of the frame starts at the yaw rate and acceleration
  // of the incumbent at this time (the yaw being flown; 0 without one): the yaw rate stays
  // continuous across replans (core/yaw_policy.h). The dead ends met so far enter the frame's
  // costs (FrameInput::dead_ends). The frame is copied only for these.
  if (incumbent_yaw) {
    const double elapsed = t_now - incumbent_->t_start;
    adjusted->emplace(frame_in);
    const core::YawState flown = incumbent_yaw->StateAt(incumbent_->trajectory(), elapsed);
    (*adjusted)->yaw.rate = flown.rate;
    (*adjusted)->yaw.acceleration = flown.acceleration;
  }
  if (!way_outs_.empty()) {
    if (!*adjusted) adjusted->emplace(frame_in);
    (*adjusted)->dead_ends = dead_ends();
  }
  return *adjusted ? **adjusted : frame_in;
}

core::Status RecedingHorizonPlanner::RecheckRest(const FrameInput& in, double t_now,
                                                 const std::optional<core::YawProfile>& incumbent_yaw,
                                                 CollisionStage& collision, kernels::Backend backend,
                                                 FrameEngine* engine, StepResult* r) const {
  if (!incumbent_) return core::Status::Ok();
  const double elapsed = t_now - incumbent_->t_start;
  const double rest_T = incumbent_->choice.T - elapsed;
  if (rest_T <= kMinRestS) return core::Status::Ok();
  const core::Trajectory traj = incumbent_->trajectory();
  Choice spec;
  spec.p0 = traj.Position(elapsed);
  spec.v0 = traj.Velocity(elapsed);
  spec.a0 = traj.Acceleration(elapsed);
  spec.pf = incumbent_->choice.pf;
  spec.T = rest_T;
  // Aware: the rest of the yaw being flown, from its own state now (Bellman, as the
  // position's), to the same end yaw.
  spec.yaw0 = incumbent_yaw ? incumbent_yaw->StateAt(traj, elapsed) : in.yaw;
  spec.yaw_end = incumbent_->choice.yaw_end;
  spec.id = incumbent_->choice.id;
  Choice rest;
  CheckedOrRemembered checked(collision);
  const auto stage = EvaluateOne(in, checked, backend, spec, &rest, engine);
  if (!stage.ok()) return stage.status();
  r->incumbent_verified = *stage == core::Stage::kEvaluated;
  // Safe to go on flying: feasible and cleared, whatever its perception verdict.
  r->incumbent_clear = r->incumbent_verified || *stage == core::Stage::kPerceptionDegenerate;
  r->incumbent_remembered = r->incumbent_clear && checked.remembered();
  r->incumbent_rest = rest;
  return core::Status::Ok();
}

bool RecedingHorizonPlanner::Adopt(const FrameInput& in, double t_now, StepResult* r) {
  const bool have_candidate = r->frame.best.has_value();
  // A rest re-planned from an off-track state that this frame verifies is cleared from now on.
  if (incumbent_ && !incumbent_->cleared && r->incumbent_verified)
    incumbent_ = Incumbent{*r->incumbent_rest, t_now, in.odometer, true};
  if (have_candidate && (!r->incumbent_verified || r->frame.best->c_tot < r->incumbent_rest->c_tot)) {
    incumbent_ = Incumbent{*r->frame.best, t_now, in.odometer};
    r->switched = true;
  }
  return have_candidate || r->incumbent_verified;
}

void RecedingHorizonPlanner::BrakeOrKeep(const FrameInput& in, double t_now, CollisionStage& collision,
                                         StepResult* r) {
  // Nothing this frame and its memory clear is left to fly: stop on the held stop. Only when
  // no stop clears either, keep following the incumbent (it ends at rest, and was cleared
  // when chosen) and report it (docs/safety.md). An incumbent that is clear but
  // perception-degenerate (too few features along it) is kept: that is no danger.
  // A rest that is not cleared only because the view and the memory no longer cover it was
  // cleared when chosen; in a static world it stays free while the estimate's drift since
  // then is within the margin between the planning and the true radius.
  if (r->incumbent_rest && !r->incumbent_clear) {
    r->obstacle_seen = collision.SeesObstacle(r->incumbent_rest->trajectory());
    const double drift = in.config.memory.drift_per_m * (in.odometer - incumbent_->odometer);
    r->certificate_held =
        incumbent_->cleared && !r->obstacle_seen && drift < in.config.radius_plan - in.config.radius_true;
  }
  if (r->stop && r->incumbent_rest && !r->incumbent_clear && !r->certificate_held) {
    incumbent_ = Incumbent{*r->stop, t_now, in.odometer};
    r->switched = true;
    r->status = StepStatus::kBraking;
  } else {
    r->status = StepStatus::kNoSolution;
  }
}

core::Status RecedingHorizonPlanner::TakeWayOut(const FrameInput& in, double t_now, CollisionStage& collision,
                                                kernels::Backend backend, FrameEngine* engine, StepResult* r) {
  // At rest with nothing ahead that clears: a way out that changes the view (backing off or
  // stepping aside into space the memory saw free), rather than hovering for ever.
  if (r->incumbent_rest || !in.config.way_out || in.state.v.norm() >= kWayOutSpeed) return core::Status::Ok();
  std::vector<int> taken;
  for (const WayOutTaken& w : way_outs_)
    if ((w.p - in.state.p).norm() <= kWayOutSamePlace) taken.push_back(w.kind);
  int kind = -1;
  auto out = WayOut(in, collision, backend, engine, taken, &kind);
  if (!out.ok()) return out.status();
  if (*out) {
    way_outs_.push_back({in.state.p, kind});
    if (way_outs_.size() > kMaxWayOuts) way_outs_.erase(way_outs_.begin());
    incumbent_ = Incumbent{**out, t_now, in.odometer};
    r->switched = true;
    r->way_out = true;
    r->status = StepStatus::kOk;
  }
  return core::Status::Ok();
}

std::pair<double, double> RecedingHorizonPlanner::TrackError(const core::VehicleState& state, double t_now) const {
  if (!incumbent_) return {0.0, 0.0};
  const core::Trajectory traj = incumbent_->trajectory();
  const double t = std::clamp(t_now - incumbent_->t_start, 0.0, incumbent_->choice.T);
  return {(state.p - traj.Position(t)).norm(), (state.v - traj.Velocity(t)).norm()};
}

void RecedingHorizonPlanner::Rebase(const FrameInput& in, double t_now, bool same_path) {
  if (!incumbent_) return;
  const Choice& c = incumbent_->choice;
  const double elapsed = t_now - incumbent_->t_start;
  const double rest_T = c.T - elapsed;
  if (rest_T <= kMinRestS) {
    incumbent_.reset();
    return;
  }
  // Translated by the position error: for a jump of the estimate (the vehicle did not move,
  // its estimate did) this is the incumbent's rest itself in the new estimate's terms, since
  // the min-jerk trajectory is translation-equivariant; for a push it is the rest moved with
  // the vehicle. The velocity and acceleration are the state's.
  const core::Trajectory flown = incumbent_->trajectory();
  const core::Vec3 offset = in.state.p - flown.Position(elapsed);
  Choice spec;
  spec.p0 = in.state.p;
  spec.v0 = in.state.v;
  spec.a0 = in.state.a;
  spec.pf = c.pf + offset;
  spec.T = rest_T;
  spec.yaw0 = in.yaw.angle;
  spec.yaw_end = c.yaw_end;
  spec.id = c.id;
  if (in.config.yaw_mode == core::YawMode::kAware) {
    // The estimate's yaw, turning as the flown yaw turns now.
    const core::YawState now = c.yaw(in.config.yaw_policy(in.goal)).StateAt(flown, elapsed);
    spec.yaw0.rate = now.rate;
    spec.yaw0.acceleration = now.acceleration;
  }
  // The same path in the new estimate's terms keeps its certificate (when it was cleared and
  // the odometer then); a new path has none until a frame verifies it.
  const Incumbent rebased{spec, t_now, same_path ? incumbent_->odometer : in.odometer, same_path && incumbent_->cleared};
  incumbent_ = rebased;
}

core::Expected<StepResult> RecedingHorizonPlanner::Hold(const FrameInput& in, double t_now, CollisionStage& collision,
                                                        kernels::Backend backend) {
  StepResult r;
  r.status = StepStatus::kHolding;
  auto stop = VerifiedStop(in, collision, backend);
  if (!stop.ok()) return stop.status();
  r.stop = *stop;
  if (r.stop) {
    incumbent_ = Incumbent{*r.stop, t_now, in.odometer, true};
    r.switched = true;
  }
  return r;
}

std::vector<core::Vec3> RecedingHorizonPlanner::dead_ends() const {
  std::vector<core::Vec3> ends;
  for (const WayOutTaken& w : way_outs_) {
    bool known = false;
    for (const core::Vec3& e : ends) known = known || (e - w.p).norm() <= kDeadEndRadius;
    if (!known) ends.push_back(w.p);
  }
  return ends;
}

}  // namespace paplan::scheduler
