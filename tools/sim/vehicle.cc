#include "sim/vehicle.h"

#include <algorithm>
#include <cmath>

namespace paplan::sim {

using core::Mat3;
using core::Vec3;

namespace {

Mat3 RotZ(double a) { return Eigen::AngleAxisd(a, Vec3::UnitZ()).toRotationMatrix(); }

double WrapAngle(double a) { return std::atan2(std::sin(a), std::cos(a)); }

}  // namespace

core::Status VehicleOptions::Validate() const {
  if (!(lag_s >= 0.0 && std::isfinite(lag_s))) return core::Status::InvalidArgument("vehicle.lag_s: must be >= 0");
  if (!(integration_step_s > 0.0)) return core::Status::InvalidArgument("vehicle.integration_step_s: must be > 0");
  return core::Status::Ok();
}

Vehicle::Vehicle(const VehicleOptions& options, const Vec3& start, double start_yaw)
    : options_(options), lag_p_(start), hold_p_(start), hold_yaw_(start_yaw) {
  UpdateState();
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
  s.yaw = r.yaw;
  s.yaw_rate = r.yaw_rate;
  core::AttitudeAndRates(s.acceleration, s.jerk, s.yaw, s.yaw_rate, &s.R_WB, &s.omega, &s.thrust);
}

void Vehicle::Follow(const core::Trajectory& traj, const Vec3& goal, double yaw_hold_radius, const Mat3& R_WB_est) {
  Follow(traj, core::FaceGoal(goal, yaw_hold_radius), R_WB_est);
}

void Vehicle::Follow(const core::Trajectory& traj, const core::YawPolicy& yaw, const Mat3& R_WB_est) {
  const Vec3 r_now = ReferenceAt(t_).p;
  const double yaw_est = core::YawOfAttitude(R_WB_est);
  yaw_delta_ = WrapAngle(core::YawOfAttitude(state_.R_WB) - yaw_est);
  R_delta_ = RotZ(yaw_delta_);
  traj_ = traj;
  anchor_ = r_now - R_delta_ * traj.Position(0.0);
  yaw_profile_.emplace(traj, yaw, yaw_est);
  t0_ = t_;
  has_plan_ = true;
  UpdateState();
}

void Vehicle::AdvanceTo(double t) {
  if (!(t > t_)) return;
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
  t_ = t;
  UpdateState();
}

double Vehicle::PlanTimeLeft() const { return has_plan_ ? std::max(0.0, traj_.duration() - (t_ - t0_)) : 0.0; }

bool Vehicle::Incumbent(const Vec3& p_est, const Vec3& v_est, const Vec3& a_est, const Mat3& R_WB_est,
                        core::Trajectory* out) const {
  const double left = PlanTimeLeft();
  if (left < 1e-3) return false;
  const Vec3 end_true = R_delta_ * traj_.Position(traj_.duration()) + anchor_;
  const double true_to_est = WrapAngle(core::YawOfAttitude(R_WB_est) - core::YawOfAttitude(state_.R_WB));
  const Vec3 end_est = p_est + RotZ(true_to_est) * (end_true - state_.position);
  *out = core::Trajectory::MinJerk(p_est, v_est, a_est, end_est, left);
  return true;
}

}  // namespace paplan::sim
