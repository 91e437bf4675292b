// The yaw rule (SPEC §3): one description, YawPolicy, and its resolution along one trajectory,
// YawProfile, that every backend evaluates.
//
// A yaw rule has two parts:
// - the free yaw ψ_free(t), ψ̇_free(t), a closed form of the flat outputs that depends on the mode;
// - the holds: closed intervals [begin, end] of [0, T] in which ψ is held constant (ψ̇ = 0) at
//   the free yaw of the interval's start, or at the vehicle's current yaw when the interval
//   starts at t = 0. They are the sets where a mode-specific polynomial q(t) is negative, cut at
//   its exact real roots; YawProfile resolves them once per trajectory.
//
// Modes:
// - kFaceGoal (the default, SPEC §3): ψ_free = atan2(g_y − y, g_x − x), ψ̇_free = (d_y v_x −
//   d_x v_y)/‖d_xy‖² with d = g − s(t); held inside the horizontal hold_radius around the goal,
//   q(t) = ‖g_xy − s_xy(t)‖² − r² (degree 10). hold_radius ≤ 0: never held.
// - kFaceVelocity: ψ_free = atan2(v_y, v_x), ψ̇_free = (v_x a_y − v_y a_x)/‖v_xy‖²; held while
//   the horizontal speed is below min_speed, q(t) = ‖v_xy(t)‖² − v_min² (degree 8), where the
//   velocity's direction is ill-conditioned (ψ̇ grows like ‖a‖/‖v_xy‖) and undefined at rest.
//   Every min-jerk candidate ends at rest, so it ends held at its last direction of travel (a
//   hold that reaches T has end = +∞, so that a sample time rounded past T stays held), and one
//   that starts (nearly) hovering starts held at the current yaw. min_speed ≤ 0: never held
//   (then a lane at rest faces +x, as atan2(0, 0) = 0).
// Like the goal rule, a hold that ends before T hands over to the free yaw without blending.
// - kAware: the yaw is a decision variable, a fourth flat output planned like the position. Each
//   candidate carries its own end yaw ψ_T (the sampler draws it, PlannerConfig::yaw_spread
//   around facing the goal from the end point, and the perception cost chooses among the
//   candidates, so the yaw that keeps the features in view wins), and ψ(t) is the minimum-jerk
//   quintic from the current (ψ₀, ψ̇₀, ψ̈₀) to rest at ψ_T after T. ψ_T is taken as given, not
//   modulo 2π: whoever draws a new end yaw picks the short way round (AwareEndYaw), and the
//   rest of a plan keeps the plan's ψ_T whatever the yaw has turned through since. Like the position's, its rest from any time t is the
//   minimum-jerk quintic from its own state at t (Bellman), so the receding horizon re-checks
//   the motion being flown, and a new plan starts at the incumbent's yaw rate and acceleration,
//   so the yaw rate is continuous across replans. From rest (ψ̇₀ = ψ̈₀ = 0) it is the blend
//   ψ₀ + Δ b(t/T), b(τ) = 10τ³ − 15τ⁴ + 6τ⁵, whose rate peaks at 1.875 |Δ|/T at T/2. Without an
//   end yaw (NaN) ψ_T is left free, ψ₀ + ψ̇₀T/2 + ψ̈₀T²/12 (the end point of a stop). Past T the
//   yaw stays at ψ(T). Never held. Lane parameters: the quintic's six ascending coefficients.
//
// Where a mode lives — the places to touch to add one, each a case next to the others:
//   1. YawMode, ToString/ParseYawMode, YawPolicy's parameters (this header, yaw_policy.cc);
//   2. yaw_policy.cc: HoldPolynomial (the hold set), FreeYaw (the scalar free yaw) and
//      YawProfile::lane_params (the per-lane parameters the vector evaluators read);
//   3. kernels/perception_simd.cc: FreeYaw, the vector free yaw over a candidate's samples
//      (also the `cuda` backend's, which samples on the host with the SIMD sampler);
//   4. docs/input_formats.md: the name `planner.yaw_mode` takes (core/config.cc reads it with
//      ParseYawMode, so it needs no change).
// core::CandidateBatch stores the resolved form per lane (mode, lane_params, holds) without
// knowing any mode, and the scalar reference (kernels/perception_reference.h) evaluates
// YawProfile itself.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <string_view>
#include <vector>

#include "paplan/core/trajectory.h"
#include "paplan/core/types.h"

namespace paplan::core {

inline constexpr double kDefaultYawHoldRadius = 0.3;  // m (SPEC §3)
inline constexpr double kDefaultYawMinSpeed = 0.3;    // m/s, kFaceVelocity's hold threshold

// kAware from rest: the quintic rest-to-rest blend b(τ), τ clamped to [0, 1]; b′ peaks at 1.875.
inline double YawBlend(double tau) {
  tau = tau < 0.0 ? 0.0 : (tau > 1.0 ? 1.0 : tau);
  return tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau));
}
inline constexpr double kYawBlendPeakRate = 1.875;  // max b′ (at τ = 1/2)
// max |ψ̇| over [0, T] of the quintic ψ(t) = Σ c[k] t^k (kAware's lane parameters), exactly:
// at an end or at a root of ψ̈ inside.
double MaxYawRate(const double* c, double T);
// An angle wrapped to (−π, π].
double WrapAngle(double a);
// kAware: the end yaw that reaches the angle `target` from current_yaw the short way round,
// current_yaw + WrapAngle(target − current_yaw).
double AwareEndYaw(double current_yaw, double target);

// The yaw and its first two derivatives at one instant (rad, rad/s, rad/s²): where a kAware
// yaw starts, and what a replan continues from the plan being flown. A bare angle converts to
// the yaw at rest there (ψ̇ = ψ̈ = 0), which is all that the holding modes read.
struct YawState {
  double angle = 0.0;
  double rate = 0.0;
  double acceleration = 0.0;
  YawState() = default;
  YawState(double angle_rad) : angle(angle_rad) {}  // NOLINT(google-explicit-constructor): at rest
  YawState(double angle_rad, double rate_rad_s, double acceleration_rad_s2)
      : angle(angle_rad), rate(rate_rad_s), acceleration(acceleration_rad_s2) {}
};

enum class YawMode : std::uint8_t {
  kFaceGoal = 0,      // "goal"
  kFaceVelocity = 1,  // "velocity"
  kAware = 2,         // "aware": a sampled end yaw per candidate, chosen by the cost
};
const char* ToString(YawMode mode);
// "goal", "velocity" or "aware"; false for any other name.
bool ParseYawMode(std::string_view name, YawMode* mode);

// What the yaw does, for every trajectory of a frame.
struct YawPolicy {
  YawMode mode = YawMode::kFaceGoal;
  Vec3 goal = Vec3::Zero();                     // m, world (kFaceGoal)
  double hold_radius = kDefaultYawHoldRadius;   // m, horizontal (kFaceGoal)
  double min_speed = kDefaultYawMinSpeed;       // m/s, horizontal (kFaceVelocity)
};

// The goal-facing policy of SPEC §3.
inline YawPolicy FaceGoal(const Vec3& goal, double hold_radius = kDefaultYawHoldRadius) {
  YawPolicy p;
  p.mode = YawMode::kFaceGoal;
  p.goal = goal;
  p.hold_radius = hold_radius;
  return p;
}

// Per-lane parameters of the free yaw for the vector evaluators: kFaceGoal (g_x, g_y, then
// zeros); kFaceVelocity none (zeros); kAware the quintic's coefficients c[0..5].
inline constexpr int kYawParams = 6;

// The yaw along one trajectory: the policy with its holds resolved once at construction.
class YawProfile {
 public:
  // current.angle is held when the trajectory starts inside a hold; kAware starts from all of
  // `current` and ends at rest at end_yaw (as given, not modulo 2π; NaN: left free, as a stop's
  // end point). The other modes ignore the rate, the acceleration and end_yaw.
  YawProfile(const Trajectory& traj, const YawPolicy& policy, const YawState& current,
             double end_yaw = std::numeric_limits<double>::quiet_NaN());
  // The goal-facing rule, YawProfile(traj, FaceGoal(goal, hold_radius), current_yaw).
  YawProfile(const Trajectory& traj, const Vec3& goal, double current_yaw,
             double hold_radius = kDefaultYawHoldRadius);

  // ψ(t) and ψ̇(t) (rad, rad/s), for the same traj as at construction.
  void Evaluate(const Trajectory& traj, double t, double* yaw, double* yaw_rate) const;
  // ψ̈(t) (rad/s²) under kAware (where a new plan starts from it); 0 under the other modes.
  double YawAcceleration(double t) const;
  // (ψ, ψ̇, ψ̈) at t: what a plan that starts at t continues from.
  YawState StateAt(const Trajectory& traj, double t) const;
  // Intervals [begin, end] (s, closed, ascending, disjoint, in [0, T] except kFaceVelocity's
  // end = +∞ above) in which the yaw is held, with the held value (rad).
  struct Hold {
    double begin, end, yaw;
  };
  const std::vector<Hold>& holds() const { return holds_; }
  const YawPolicy& policy() const { return policy_; }
  YawMode mode() const { return policy_.mode; }
  std::array<double, kYawParams> lane_params() const;

 private:
  YawPolicy policy_;
  std::vector<Hold> holds_;
  std::array<double, 6> aware_{};  // kAware: ψ(t)'s ascending coefficients
  double aware_T_ = 0.0;
};

}  // namespace paplan::core
