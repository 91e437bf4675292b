// The simulated vehicle (docs/simulator.md, "The vehicle"): it tracks the planned trajectory,
// perfectly by default or through a first-order lag.
//
// The planner plans in the VIO's frame: from the ESTIMATED state, towards the goal, with the
// yaw of its yaw rule (core/yaw_policy.h: facing the goal, SPEC §3, or the velocity). The flight controller makes the vehicle execute that motion
// from where it truly is, so the vehicle's reference is the plan moved rigidly into the true
// world: r(t) = R_δ (Γ(t − t0) − Γ(0)) + r⁻(t0), where t0 is the planning time, r⁻(t0) is
// where the previous reference was at t0 (the reference stays continuous) and R_δ is the yaw
// rotation by ψ_true − ψ_est at t0. Both yaws are the flatness yaw ψ of SPEC §3 of the true and
// the estimated attitude, core::YawOfAttitude, the same ψ in which the planner planned (from
// PlanRequest::estimated_yaw); the heading of the body x axis is another angle once the vehicle
// tilts, and mixing the two rotated the flown plan by up to 10°. (Roll and pitch are observable through gravity, so the yaw
// is the VIO's only rotation error that matters here.) The reference yaw is the plan's yaw plus
// the same offset. A VIO error thus moves the vehicle off its plan, towards obstacles too.
// Before the first plan, and after the end of a plan (at rest), the reference holds.
// Tracking: lag_s = 0 gives p = r exactly. lag_s = τ > 0 gives ṗ = (r − p)/τ, integrated by RK4
// in steps of at most integration_step_s; then v = (r − p)/τ, a = (ṙ − v)/τ, j = (r̈ − a)/τ
// exactly, and the attitude and body rates follow from (a, j, ψ, ψ̇) by flatness (SPEC §3).
// Rigid body (rigid_body = true): instead of being put on the reference, the vehicle is a rigid
// body flown by a geometric tracking controller (Lee, Leok, McClamroch, "Geometric tracking
// control of a quadrotor UAV on SE(3)", CDC 2010) towards the same reference, integrated at
// 1/rigid.step_s (1 kHz by default, at least 200 Hz). The controller, in the z-up world frame,
// with e_x = p − r, e_v = v − ṙ:
//   A = −k_x e_x − k_v e_v + r̈ + g e_3 (the wanted specific force), f_cmd = A · R e_3, clipped
//   to [f_min, f_max] (SPEC §10, mass-normalised);
//   R_d = the attitude of A with the reference yaw ψ (core::AttitudeFromAcceleration, the
//   flatness yaw of SPEC §3); Ω_d the reference's flatness body rates, clipped to ω_max;
//   e_R = ½ (R_dᵀR − RᵀR_d)^∨, e_Ω = Ω − RᵀR_d Ω_d;
//   M_cmd = J(−k_R e_R − k_Ω e_Ω) + Ω × JΩ − J Ω̂ RᵀR_d Ω_d (Lee's law with gains k_R J, k_Ω J
//   and without the Ω̇_d feed-forward).
// The rotors lag: thrust and moment follow their commands through a first-order lag of
// motor_time_constant_s (exact per step). Dynamics: v̇ = f R e_3 − g e_3, JΩ̇ = M − Ω × JΩ,
// Ṙ = R Ω̂ (semi-implicit Euler, R ← R Exp(Ω h)). The state the sensors see is the body's: p,
// v, a = f R e_3 − g e_3, R_WB, ω = Ω, ψ = YawOfAttitude(R_WB), jerk and ψ̇ by finite
// difference over the last step.
// Units: SI, world frame W.
#pragma once

#include <limits>
#include <optional>

#include "paplan/core/flatness.h"
#include "paplan/core/status.h"
#include "paplan/core/trajectory.h"
#include "paplan/core/yaw_policy.h"

namespace paplan::sim {

// The rigid body's parameters (see above). The defaults: a 1 kg quadrotor with SPEC §10's
// limits, 30 ms motor lag, position loop ω_n = 4 rad/s (ζ = 0.7), attitude loop 15 rad/s
// (ζ = 0.7).
struct RigidBodyOptions {
  double mass_kg = 1.0;  // the thrust limits are per unit mass, so the mass only scales M and J
  core::Vec3 inertia_kg_m2 = core::Vec3(0.005, 0.005, 0.009);  // diagonal of J
  double thrust_min_m_s2 = 5.0, thrust_max_m_s2 = 30.0;  // f_min, f_max (SPEC §10)
  double omega_max_rad_s = 20.0;                          // ω_max (SPEC §10)
  double motor_time_constant_s = 0.03;
  double k_x = 16.0, k_v = 5.6;         // 1/s², 1/s (per unit mass)
  double k_R = 225.0, k_omega = 21.0;   // 1/s², 1/s (times J)
  double step_s = 1e-3;                 // integration step, at most 1/200 s

  core::Status Validate() const;
};

struct VehicleOptions {
  double lag_s = 0.0;                // 0: perfect tracking
  double integration_step_s = 1e-3;  // RK4 step for the lag
  bool rigid_body = false;           // true: the rigid body and its controller (then lag_s is unused)
  RigidBodyOptions rigid;

  core::Status Validate() const;
};

// The yaw of a plan under the aware rule (core/yaw_policy.h), in its estimate's frame: the end
// yaw (NaN: none, as under the other rules) and the rate and acceleration it starts with (its
// start angle is the estimate's, ψ_est below, which Follow takes from the estimated attitude).
struct AwareYaw {
  double end = std::numeric_limits<double>::quiet_NaN();
  double rate = 0.0, acceleration = 0.0;
};

class Vehicle {
 public:
  Vehicle(const VehicleOptions& options, const core::Vec3& start, double start_yaw);

  // A plan made at the current time from the estimate (its position is Γ(0), its attitude
  // R_WB_est, its yaw ψ_est = YawOfAttitude(R_WB_est)): traj and goal are in the estimate's
  // frame; the yaw follows YawProfile(traj, goal, ψ_est, yaw_hold_radius).
  void Follow(const core::Trajectory& traj, const core::Vec3& goal, double yaw_hold_radius,
              const core::Mat3& R_WB_est);
  // The same for a plan made age_s ago (planning latency): R_WB_est and R_WB_true are the
  // estimated and the true attitude when it was planned, whose yaw offset maps it into the true
  // world. The vehicle joins it where its time stamp says, at Γ(age_s) now, re-anchored at the
  // current reference position (so the position stays continuous).
  void Follow(const core::Trajectory& traj, const core::Vec3& goal, double yaw_hold_radius,
              const core::Mat3& R_WB_est, const core::Mat3& R_WB_true, double age_s);
  // The same with any yaw rule (core::YawPolicy, its goal in the estimate's frame): the yaw
  // follows YawProfile(traj, yaw, {ψ_est, aware.rate, aware.acceleration}, aware.end), as the
  // planner that planned traj with that rule.
  void Follow(const core::Trajectory& traj, const core::YawPolicy& yaw, const core::Mat3& R_WB_est,
              const AwareYaw& aware = {});
  // Both: any yaw rule, a plan made age_s ago.
  void Follow(const core::Trajectory& traj, const core::YawPolicy& yaw, const core::Mat3& R_WB_est,
              const core::Mat3& R_WB_true, double age_s, const AwareYaw& aware = {});
  // Moves time forward to t (>= time()).
  void AdvanceTo(double t);

  // Disturbances (fault injection, sim/faults.h; never used without faults). Push: a gust, the
  // velocity impulse dv (world frame, m/s) now. SetWind: from now on a steady wind w (m/s)
  // with linear drag, a = drag (w − v) per unit mass. The rigid body feels both physically (its
  // velocity jumps; the drag enters its dynamics, and its controller, which has no integral
  // term, is left with a steady error). The other vehicles carry a disturbance e(t) on top of
  // the tracked position, e'' = −k_x e − k_v e' + drag (w − ṙ − e') (the rigid body's position
  // loop gains, rigid.k_x and rigid.k_v), which a gust starts with e' = dv and the tracking then
  // removes; p, v, a and j include e and its derivatives, the attitude follows by flatness.
  void Push(const core::Vec3& dv);
  void SetWind(const core::Vec3& w, double drag);
  // The disturbance e(t) of the non-rigid vehicles (zero for the rigid body).
  const core::Vec3& disturbance() const { return dist_e_; }

  double time() const { return t_; }
  // The true state at time(): position, derivatives, yaw, R_WB and body rates.
  const core::FlatState& state() const { return state_; }
  bool has_plan() const { return has_plan_; }
  // Seconds left on the current plan (0 without one).
  double PlanTimeLeft() const;

 private:
  struct Reference {
    core::Vec3 p, v, a, j;
    double yaw, yaw_rate;
  };
  Reference ReferenceAt(double t) const;
  void UpdateState();
  // The rigid body: one controller and integration step of length h from time t.
  void RigidStep(double t, double h);
  void RigidState(double h);

  VehicleOptions options_;
  double t_ = 0.0;
  core::FlatState state_;
  core::Vec3 lag_p_;  // the lagged position
  // The current plan.
  bool has_plan_ = false;
  core::Trajectory traj_;
  std::optional<core::YawProfile> yaw_profile_;
  double t0_ = 0.0;
  core::Mat3 R_delta_ = core::Mat3::Identity();
  double yaw_delta_ = 0.0;
  core::Vec3 anchor_ = core::Vec3::Zero();  // r(t0) − R_δ Γ(0)
  // Before the first plan.
  core::Vec3 hold_p_;
  double hold_yaw_;
  // The rigid body: position, velocity, attitude, body rates, and the rotors' actual
  // (lagged) specific thrust and moment.
  struct Body {
    core::Vec3 p, v, omega, moment;
    core::Mat3 R;
    double thrust = 0.0;
  };
  Body body_;
  core::Vec3 previous_acceleration_ = core::Vec3::Zero();
  double previous_yaw_ = 0.0;
  // Disturbances (Push, SetWind): the wind and its drag, and the non-rigid vehicles' e, e'.
  bool disturbed_ = false;  // false: nothing of this is used (the fault-free vehicle)
  core::Vec3 wind_ = core::Vec3::Zero();
  double drag_ = 0.0;
  core::Vec3 dist_e_ = core::Vec3::Zero(), dist_v_ = core::Vec3::Zero();
  core::Vec3 DisturbanceAcceleration(const core::Vec3& e, const core::Vec3& ev, const core::Vec3& ref_v) const;
  core::Vec3 BodyAcceleration() const;
  void AdvanceDisturbance(double t0, double t1);
};

}  // namespace paplan::sim
