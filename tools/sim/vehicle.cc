#include "sim/vehicle.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace paplan::sim {

using core::Mat3;
using core::Vec3;

namespace {

Mat3 RotZ(double a) { return Eigen::AngleAxisd(a, Vec3::UnitZ()).toRotationMatrix(); }

double WrapAngle(double a) { return std::atan2(std::sin(a), std::cos(a)); }

// The vector of a skew-symmetric matrix (the inverse of core::Skew).
Vec3 Vee(const Mat3& S) { return Vec3(S(2, 1), S(0, 2), S(1, 0)); }

Mat3 ExpSO3(const Vec3& w) {
  const double a = w.norm();
  if (a < 1e-12) return Mat3::Identity() + core::Skew(w);
  return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

}  // namespace

core::Status RigidBodyOptions::Validate() const {
  auto bad = [](const char* field, const char* why) {
    return core::Status::InvalidArgument(std::string("vehicle.rigid.") + field + ": " + why);
  };
  if (!(mass_kg > 0.0)) return bad("mass_kg", "must be > 0");
  if (!(inertia_kg_m2.minCoeff() > 0.0)) return bad("inertia_kg_m2", "must be > 0 on every axis");
  if (!(thrust_min_m_s2 >= 0.0 && thrust_max_m_s2 > core::kGravity && thrust_max_m_s2 > thrust_min_m_s2 &&
        thrust_min_m_s2 < core::kGravity))
    return bad("thrust_max_m_s2", "need 0 <= thrust_min < g < thrust_max");
  if (!(omega_max_rad_s > 0.0)) return bad("omega_max_rad_s", "must be > 0");
  if (!(motor_time_constant_s >= 0.0)) return bad("motor_time_constant_s", "must be >= 0");
  if (!(k_x > 0.0 && k_v > 0.0 && k_R > 0.0 && k_omega > 0.0)) return bad("k_x", "the gains must be > 0");
  if (!(step_s > 0.0 && step_s <= 1.0 / 200.0)) return bad("step_s", "must be in (0, 1/200] s");
  return core::Status::Ok();
}

core::Status VehicleOptions::Validate() const {
  if (!(lag_s >= 0.0 && std::isfinite(lag_s))) return core::Status::InvalidArgument("vehicle.lag_s: must be >= 0");
  if (!(integration_step_s > 0.0)) return core::Status::InvalidArgument("vehicle.integration_step_s: must be > 0");
  if (rigid_body) return rigid.Validate();
  return core::Status::Ok();
}

Vehicle::Vehicle(const VehicleOptions& options, const Vec3& start, double start_yaw)
    : options_(options), lag_p_(start), hold_p_(start), hold_yaw_(start_yaw) {
  // The rigid body starts hovering at the start.
  body_.p = start;
  body_.v = body_.omega = body_.moment = Vec3::Zero();
  body_.R = core::AttitudeFromAcceleration(Vec3::Zero(), start_yaw);
  body_.thrust = core::kGravity;
  previous_yaw_ = start_yaw;
  UpdateState();
}

void Vehicle::RigidStep(double t, double h) {
  const RigidBodyOptions& o = options_.rigid;
  const Reference r = ReferenceAt(t);
  Body& b = body_;
  const Vec3 e3 = Vec3::UnitZ();
  const Mat3 J = o.inertia_kg_m2.asDiagonal();
  // Position loop: the wanted specific force, its thrust along the body's z.
  Vec3 A = -o.k_x * (b.p - r.p) - o.k_v * (b.v - r.v) + r.a + core::kGravity * e3;
  A.z() = std::max(A.z(), 0.1 * core::kGravity);  // never ask to point the rotors down
  const double f_cmd = std::clamp(A.dot(b.R * e3), o.thrust_min_m_s2, o.thrust_max_m_s2);
  // Attitude loop on SO(3).
  const Mat3 R_d = core::AttitudeFromAcceleration(A - core::kGravity * e3, r.yaw);
  Mat3 R_ref;
  Vec3 omega_d;
  double f_ref;
  core::AttitudeAndRates(r.a, r.j, r.yaw, r.yaw_rate, &R_ref, &omega_d, &f_ref);
  if (omega_d.norm() > o.omega_max_rad_s) omega_d *= o.omega_max_rad_s / omega_d.norm();
  const Mat3 RtRd = b.R.transpose() * R_d;
  const Vec3 e_R = 0.5 * Vee(R_d.transpose() * b.R - RtRd);
  const Vec3 omega_d_body = RtRd * omega_d;
  const Vec3 e_omega = b.omega - omega_d_body;
  const Vec3 M_cmd = o.mass_kg * (J * (-o.k_R * e_R - o.k_omega * e_omega) + b.omega.cross(J * b.omega) -
                                  J * core::Skew(b.omega) * omega_d_body);
  // Rotor lag (exact for a constant command over the step), then the rigid-body dynamics.
  const double alpha = o.motor_time_constant_s > 0.0 ? 1.0 - std::exp(-h / o.motor_time_constant_s) : 1.0;
  b.thrust += alpha * (f_cmd - b.thrust);
  b.moment += alpha * (M_cmd - b.moment);
  const Mat3 mJ = o.mass_kg * J;
  const Vec3 omega_dot = mJ.inverse() * (b.moment - b.omega.cross(mJ * b.omega));
  Vec3 accel = b.thrust * (b.R * e3) - core::kGravity * e3;
  if (disturbed_) accel += drag_ * (wind_ - b.v);  // the wind's drag (SetWind)
  b.omega += h * omega_dot;
  b.R = b.R * ExpSO3(h * b.omega);
  b.v += h * accel;
  b.p += h * b.v;
}

void Vehicle::RigidState(double h) {
  core::FlatState& s = state_;
  const Body& b = body_;
  s.position = b.p;
  s.velocity = b.v;
  s.acceleration = b.thrust * (b.R * Vec3::UnitZ()) - core::kGravity * Vec3::UnitZ();
  if (disturbed_) s.acceleration = BodyAcceleration();
  s.jerk = h > 0.0 ? Vec3((s.acceleration - previous_acceleration_) / h) : Vec3::Zero();
  s.R_WB = b.R;
  s.omega = b.omega;
  s.thrust = b.thrust;
  s.yaw = core::YawOfAttitude(b.R);
  s.yaw_rate = h > 0.0 ? WrapAngle(s.yaw - previous_yaw_) / h : 0.0;
}

Vehicle::Reference Vehicle::ReferenceAt(double t) const {
  Reference r;
  if (!has_plan_) {
    r.p = hold_p_;
    r.v = r.a = r.j = Vec3::Zero();
    r.yaw = hold_yaw_;
    r.yaw_rate = 0.0;
    return r;
  }
  const double T = traj_.duration();
  const bool ended = t - t0_ >= T;
  const double tau = std::clamp(t - t0_, 0.0, T);
  r.p = R_delta_ * traj_.Position(tau) + anchor_;
  // After its end a plan is at rest (min-jerk ends with ṡ = s̈ = 0; exactly, not to rounding).
  r.v = ended ? Vec3::Zero() : Vec3(R_delta_ * traj_.Velocity(tau));
  r.a = ended ? Vec3::Zero() : Vec3(R_delta_ * traj_.Acceleration(tau));
  r.j = ended ? Vec3::Zero() : Vec3(R_delta_ * traj_.Jerk(tau));
  yaw_profile_->Evaluate(traj_, tau, &r.yaw, &r.yaw_rate);
  r.yaw = WrapAngle(r.yaw + yaw_delta_);
  if (ended) r.yaw_rate = 0.0;
  return r;
}

void Vehicle::UpdateState() {
  if (options_.rigid_body) {
    RigidState(0.0);
    state_.jerk = Vec3::Zero();
    state_.yaw_rate = 0.0;
    return;
  }
  const Reference r = ReferenceAt(t_);
  core::FlatState& s = state_;
  if (options_.lag_s == 0.0) {
    s.position = r.p;
    s.velocity = r.v;
    s.acceleration = r.a;
    s.jerk = r.j;
  } else {
    const double tau = options_.lag_s;
    s.position = lag_p_;
    s.velocity = (r.p - lag_p_) / tau;
    s.acceleration = (r.v - s.velocity) / tau;
    s.jerk = (r.a - s.acceleration) / tau;
  }
  if (disturbed_) {
    // The disturbance on top of the tracking (Push, SetWind), with its derivatives.
    const RigidBodyOptions& o = options_.rigid;
    const Vec3 ea = DisturbanceAcceleration(dist_e_, dist_v_, r.v);
    const Vec3 ej = -o.k_x * dist_v_ - o.k_v * ea - drag_ * (r.a + ea);
    s.position += dist_e_;
    s.velocity += dist_v_;
    s.acceleration += ea;
    s.jerk += ej;
  }
  s.yaw = r.yaw;
  s.yaw_rate = r.yaw_rate;
  core::AttitudeAndRates(s.acceleration, s.jerk, s.yaw, s.yaw_rate, &s.R_WB, &s.omega, &s.thrust);
}

void Vehicle::Follow(const core::Trajectory& traj, const Vec3& goal, double yaw_hold_radius, const Mat3& R_WB_est) {
  Follow(traj, core::FaceGoal(goal, yaw_hold_radius), R_WB_est, state_.R_WB, 0.0);
}

void Vehicle::Follow(const core::Trajectory& traj, const Vec3& goal, double yaw_hold_radius, const Mat3& R_WB_est,
                     const Mat3& R_WB_true, double age_s) {
  Follow(traj, core::FaceGoal(goal, yaw_hold_radius), R_WB_est, R_WB_true, age_s);
}

void Vehicle::Follow(const core::Trajectory& traj, const core::YawPolicy& yaw, const Mat3& R_WB_est,
                     const AwareYaw& aware) {
  Follow(traj, yaw, R_WB_est, state_.R_WB, 0.0, aware);
}

void Vehicle::Follow(const core::Trajectory& traj, const core::YawPolicy& yaw, const Mat3& R_WB_est,
                     const Mat3& R_WB_true, double age_s, const AwareYaw& aware) {
  const Vec3 r_now = ReferenceAt(t_).p;
  const double yaw_est = core::YawOfAttitude(R_WB_est);
  yaw_delta_ = WrapAngle(core::YawOfAttitude(R_WB_true) - yaw_est);
  R_delta_ = RotZ(yaw_delta_);
  traj_ = traj;
  const double age = std::clamp(age_s, 0.0, traj.duration());
  anchor_ = r_now - R_delta_ * traj.Position(age);
  yaw_profile_.emplace(traj, yaw, core::YawState(yaw_est, aware.rate, aware.acceleration), aware.end);
  t0_ = t_ - age;
  has_plan_ = true;
  if (!options_.rigid_body) UpdateState();  // a rigid body keeps its state: only its reference changes
}

void Vehicle::AdvanceTo(double t) {
  if (!(t > t_)) return;
  if (options_.rigid_body) {
    const int steps = std::max(1, static_cast<int>(std::ceil((t - t_) / options_.rigid.step_s - 1e-9)));
    const double h = (t - t_) / steps;
    for (int i = 0; i < steps; ++i) {
      previous_acceleration_ = body_.thrust * (body_.R * Vec3::UnitZ()) - core::kGravity * Vec3::UnitZ();
      if (disturbed_) previous_acceleration_ = BodyAcceleration();
      previous_yaw_ = core::YawOfAttitude(body_.R);
      RigidStep(t_ + i * h, h);
    }
    t_ = t;
    RigidState(h);
    return;
  }
  if (options_.lag_s > 0.0) {
    const double tau = options_.lag_s;
    const int steps = std::max(1, static_cast<int>(std::ceil((t - t_) / options_.integration_step_s - 1e-9)));
    const double h = (t - t_) / steps;
    auto f = [&](double time, const Vec3& p) { return Vec3((ReferenceAt(time).p - p) / tau); };
    double time = t_;
    for (int i = 0; i < steps; ++i) {
      const Vec3 k1 = f(time, lag_p_);
      const Vec3 k2 = f(time + 0.5 * h, lag_p_ + 0.5 * h * k1);
      const Vec3 k3 = f(time + 0.5 * h, lag_p_ + 0.5 * h * k2);
      const Vec3 k4 = f(time + h, lag_p_ + h * k3);
      lag_p_ += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
      time += h;
    }
  }
  if (disturbed_) AdvanceDisturbance(t_, t);
  t_ = t;
  UpdateState();
}

Vec3 Vehicle::BodyAcceleration() const {
  const Body& b = body_;
  return b.thrust * (b.R * Vec3::UnitZ()) - core::kGravity * Vec3::UnitZ() + drag_ * (wind_ - b.v);
}

Vec3 Vehicle::DisturbanceAcceleration(const Vec3& e, const Vec3& ev, const Vec3& ref_v) const {
  const RigidBodyOptions& o = options_.rigid;
  return -o.k_x * e - o.k_v * ev + drag_ * (wind_ - ref_v - ev);
}

void Vehicle::AdvanceDisturbance(double t0, double t1) {
  if (drag_ == 0.0 && dist_e_.squaredNorm() < 1e-24 && dist_v_.squaredNorm() < 1e-24) {
    dist_e_.setZero();  // a gust's displacement that the tracking has removed
    dist_v_.setZero();
    return;
  }
  // The reference's velocity (ReferenceAt's, without the yaw).
  auto ref_v = [&](double time) -> Vec3 {
    if (!has_plan_ || drag_ == 0.0) return Vec3::Zero();
    const double T = traj_.duration();
    if (time - t0_ >= T) return Vec3::Zero();
    return R_delta_ * traj_.Velocity(std::clamp(time - t0_, 0.0, T));
  };
  const int steps = std::max(1, static_cast<int>(std::ceil((t1 - t0) / options_.rigid.step_s - 1e-9)));
  const double h = (t1 - t0) / steps;
  double time = t0;
  for (int i = 0; i < steps; ++i) {
    const Vec3 e = dist_e_, v = dist_v_;
    const Vec3 r0 = ref_v(time), r1 = ref_v(time + 0.5 * h), r2 = ref_v(time + h);
    const Vec3 k1e = v, k1v = DisturbanceAcceleration(e, v, r0);
    const Vec3 k2e = v + 0.5 * h * k1v, k2v = DisturbanceAcceleration(e + 0.5 * h * k1e, k2e, r1);
    const Vec3 k3e = v + 0.5 * h * k2v, k3v = DisturbanceAcceleration(e + 0.5 * h * k2e, k3e, r1);
    const Vec3 k4e = v + h * k3v, k4v = DisturbanceAcceleration(e + h * k3e, k4e, r2);
    dist_e_ = e + h / 6.0 * (k1e + 2.0 * k2e + 2.0 * k3e + k4e);
    dist_v_ = v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
    time += h;
  }
}

void Vehicle::Push(const Vec3& dv) {
  disturbed_ = true;
  if (options_.rigid_body) {
    body_.v += dv;
    state_.velocity = body_.v;
    state_.acceleration = BodyAcceleration();
    return;
  }
  dist_v_ += dv;
  UpdateState();
}

void Vehicle::SetWind(const Vec3& w, double drag) {
  disturbed_ = true;
  wind_ = w;
  drag_ = drag;
  if (options_.rigid_body) {
    state_.acceleration = BodyAcceleration();
    return;
  }
  UpdateState();
}

double Vehicle::PlanTimeLeft() const { return has_plan_ ? std::max(0.0, traj_.duration() - (t_ - t0_)) : 0.0; }

}  // namespace paplan::sim
