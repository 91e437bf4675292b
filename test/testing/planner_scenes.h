// Seeded scenes for scheduler tests: a textured room ahead of a hovering vehicle, and simple
// analytic collision stages that do not share code with the pyramid checker.
#pragma once

#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <random>
#include <vector>

#include "paplan/core/flatness.h"
#include "paplan/core/polynomial.h"
#include "paplan/scheduler/frame_planner.h"

namespace paplan::testing {

// A vehicle at (0, 0, 1.2) moving forward at v0 with yaw 0, goal 10 m ahead, features on the
// walls, floor and end wall of a 12 m x 6 m room. The configuration is the paper profile (SPEC
// §10): the scheduler's tests check SPEC §7–8's rules, and a test of an extension turns it on.
inline scheduler::FrameInput RoomScene(std::uint64_t seed, double forward_speed = 1.0, int n_features = 150) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  scheduler::FrameInput in;
  in.state.p = core::Vec3(0.0, 0.0, 1.2);
  in.state.v = core::Vec3(forward_speed, 0.0, 0.0);
  in.state.R_WB = core::AttitudeFromAcceleration(in.state.a, 0.0);
  in.yaw = 0.0;
  in.goal = core::Vec3(10.0, 0.0, 1.2);
  for (int i = 0; i < n_features; ++i) {
    const double r = u(rng);
    // Two draws per feature, in a fixed order: `second` first, as gcc evaluated the former
    // emplace_back(.. u(rng) .., .. u(rng)) right to left (the order of arguments is unspecified,
    // and clang takes them left to right), so that the scenes stay those of the documented
    // figures. planner_scenes_test.cc pins a hash of seeded scenes.
    const double second = u(rng);
    const double first = u(rng);
    if (r < 0.35) in.features.emplace_back(1.0 + 11.0 * first, 3.0, 3.0 * second);
    else if (r < 0.7) in.features.emplace_back(1.0 + 11.0 * first, -3.0, 3.0 * second);
    else if (r < 0.85) in.features.emplace_back(1.0 + 11.0 * first, -3.0 + 6.0 * second, 0.0);
    else in.features.emplace_back(12.0, -3.0 + 6.0 * first, 3.0 * second);
  }
  in.config = core::PlannerConfig(core::Profile::kPaper);
  in.config.seed = seed;
  in.config.threads = 1;
  return in;
}

// A vehicle at (1, 2, 1.5) m moving 0.5 m/s along x, level, yawed 0.6 rad: the candidate
// sampling tests' state.
inline core::VehicleState YawedState() {
  core::VehicleState s;
  s.p = core::Vec3(1.0, 2.0, 1.5);
  s.v = core::Vec3(0.5, 0.0, 0.0);
  s.R_WB = Eigen::AngleAxisd(0.6, core::Vec3::UnitZ()).toRotationMatrix();
  return s;
}

// The state on traj, started at t_start, at time t (perfect tracking).
inline void FollowTo(const core::Trajectory& traj, double t_start, double t, scheduler::FrameData* frame) {
  const double e = t - t_start;
  frame->state.p = traj.Position(e);
  frame->state.v = traj.Velocity(e);
  frame->state.a = traj.Acceleration(e);
}

// Obstacle: the half-space x ≥ wall_x. Free when max x(t) + radius < wall_x, found exactly from
// the roots of ẋ. Thread-safe; counts its calls.
class WallStage final : public scheduler::CollisionStage {
 public:
  WallStage(double wall_x, double radius) : wall_x_(wall_x), radius_(radius) {}
  bool IsFree(const core::Trajectory& traj, std::uint64_t) override {
    ++calls_;
    return MaxX(traj) + radius_ < wall_x_;
  }
  bool Verify(const core::Trajectory& traj) override { return MaxX(traj) + radius_ < wall_x_; }
  long long pyramids() const override { return 0; }
  long long calls() const { return calls_; }

  static double MaxX(const core::Trajectory& traj) {
    const core::Polynomial x = traj.Axis(0);
    double roots[core::Polynomial::kMaxDegree];
    const int n = x.Derivative().RealRootsIn(0.0, traj.duration(), roots);
    double best = std::max(x.Evaluate(0.0), x.Evaluate(traj.duration()));
    for (int i = 0; i < n; ++i) best = std::max(best, x.Evaluate(roots[i]));
    return best;
  }

 private:
  double wall_x_, radius_;
  std::atomic<long long> calls_{0};
};

}  // namespace paplan::testing
