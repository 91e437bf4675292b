// core::YawPolicy and its resolution core::YawProfile (core/yaw_policy.h, SPEC §3): the goal
// rule is the default and the old constructor's; the velocity-facing rule against its closed
// form, finite differences of ψ, dense sampling of its hold set, and the body rates it implies.
#include "paplan/core/yaw_policy.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <cstdio>
#include <random>
#include <tuple>

#include "paplan/core/flatness.h"
#include "testing/random_trajectories.h"

namespace paplan::core {
namespace {

YawPolicy FaceVelocity(double min_speed = kDefaultYawMinSpeed) {
  YawPolicy p;
  p.mode = YawMode::kFaceVelocity;
  p.min_speed = min_speed;
  return p;
}

double HorizontalSpeed(const Trajectory& tr, double t) {
  const Vec3 v = tr.Velocity(t);
  return std::hypot(v.x(), v.y());
}

bool Held(const YawProfile& yaw, double t) {
  for (const auto& h : yaw.holds())
    if (t >= h.begin && t <= h.end) return true;
  return false;
}

double AngleDiff(double a, double b) { return std::remainder(a - b, 2.0 * M_PI); }

TEST(YawPolicy, ParsesAndPrintsEveryMode) {
  for (YawMode m : {YawMode::kFaceGoal, YawMode::kFaceVelocity, YawMode::kAware}) {
    YawMode parsed = m == YawMode::kFaceGoal ? YawMode::kFaceVelocity : YawMode::kFaceGoal;
    ASSERT_TRUE(ParseYawMode(ToString(m), &parsed)) << ToString(m);
    EXPECT_EQ(parsed, m);
  }
  YawMode m = YawMode::kFaceVelocity;
  EXPECT_FALSE(ParseYawMode("heading", &m));
  EXPECT_FALSE(ParseYawMode("", &m));
  EXPECT_EQ(m, YawMode::kFaceVelocity);  // untouched on failure
  EXPECT_STREQ(ToString(YawMode::kFaceGoal), "goal");
  EXPECT_STREQ(ToString(YawMode::kFaceVelocity), "velocity");
  EXPECT_STREQ(ToString(YawMode::kAware), "aware");
}

TEST(YawPolicy, TheDefaultFacesTheGoalAsTheGoalConstructorDoes) {
  EXPECT_EQ(YawPolicy{}.mode, YawMode::kFaceGoal);
  EXPECT_EQ(YawPolicy{}.hold_radius, kDefaultYawHoldRadius);
  // A pass through the goal: both descriptions give the same holds and the same ψ, ψ̇, bit for bit.
  const Trajectory tr = Trajectory::MinJerk(Vec3(0, 0, 1), Vec3(1, 0, 0), Vec3::Zero(), Vec3(4, 0.05, 1), 3.0);
  const Vec3 goal(2.0, 0.0, 1.0);
  YawPolicy p;
  p.goal = goal;
  const YawProfile a(tr, goal, 0.4), b(tr, p, 0.4);
  ASSERT_EQ(a.holds().size(), 1u);
  ASSERT_EQ(b.holds().size(), 1u);
  EXPECT_EQ(a.holds()[0].begin, b.holds()[0].begin);
  EXPECT_EQ(a.holds()[0].end, b.holds()[0].end);
  EXPECT_EQ(a.holds()[0].yaw, b.holds()[0].yaw);
  for (int i = 0; i <= 30; ++i) {
    double ya, ra, yb, rb;
    a.Evaluate(tr, 0.1 * i, &ya, &ra);
    b.Evaluate(tr, 0.1 * i, &yb, &rb);
    EXPECT_EQ(ya, yb);
    EXPECT_EQ(ra, rb);
  }
  EXPECT_EQ(b.lane_params()[0], goal.x());
  EXPECT_EQ(b.lane_params()[1], goal.y());
}

TEST(VelocityYaw, FacesTheHorizontalVelocityOutsideTheHolds) {
  std::mt19937_64 rng(51);
  const YawPolicy policy = FaceVelocity();
  int compared = 0;
  for (int i = 0; i < 200; ++i) {
    const Trajectory tr = testing::RandomTrajectory(rng);
    const YawProfile yaw(tr, policy, 0.0);
    for (int k = 0; k <= 20; ++k) {
      const double t = tr.duration() * k / 20.0;
      if (Held(yaw, t)) continue;
      double psi, rate;
      yaw.Evaluate(tr, t, &psi, &rate);
      const Vec3 v = tr.Velocity(t);
      EXPECT_NEAR(AngleDiff(psi, std::atan2(v.y(), v.x())), 0.0, 1e-12) << "seed 51 trial " << i << " t " << t;
      ++compared;
    }
  }
  EXPECT_GT(compared, 2000);
}

TEST(VelocityYaw, RateMatchesFiniteDifferencesOfTheYaw) {
  std::mt19937_64 rng(52);
  const YawPolicy policy = FaceVelocity();
  const double h = 1e-6;
  double worst = 0.0;
  int compared = 0;
  for (int i = 0; i < 300; ++i) {
    const Trajectory tr = testing::RandomTrajectory(rng);
    const YawProfile yaw(tr, policy, 0.0);
    for (int k = 1; k < 20; ++k) {
      const double t = tr.duration() * k / 20.0;
      // Well outside the holds, so that t ± h are free too.
      if (HorizontalSpeed(tr, t) < 2.0 * policy.min_speed || Held(yaw, t - h) || Held(yaw, t + h)) continue;
      double psi, rate, psi_m, psi_p, unused;
      yaw.Evaluate(tr, t, &psi, &rate);
      yaw.Evaluate(tr, t - h, &psi_m, &unused);
      yaw.Evaluate(tr, t + h, &psi_p, &unused);
      const double fd = AngleDiff(psi_p, psi_m) / (2.0 * h);
      const double err = std::fabs(fd - rate) / std::max(1.0, std::fabs(rate));
      worst = std::max(worst, err);
      EXPECT_LT(err, 1e-5) << "seed 52 trial " << i << " t " << t << " rate " << rate << " fd " << fd;
      ++compared;
    }
  }
  EXPECT_GT(compared, 2000);
  std::printf("worst relative yaw-rate error vs finite differences: %.3g\n", worst);
  RecordProperty("worst_yaw_rate_error", std::to_string(worst));
}

// Hovering starts (inside the speed hold at t = 0) and fast ones, against dense sampling of the
// horizontal speed; every min-jerk candidate ends at rest, so every profile ends held.
TEST(VelocityYaw, HoldsExactlyWhereTheHorizontalSpeedIsBelowTheThreshold) {
  std::mt19937_64 rng(53);
  const YawPolicy policy = FaceVelocity();
  const double vmin = policy.min_speed;
  int start_held = 0, start_free = 0;
  for (int trial = 0; trial < 400; ++trial) {
    testing::TrajectoryDraw draw;
    draw.max_speed = trial % 2 == 0 ? 0.1 : 3.0;
    const Trajectory tr = testing::RandomTrajectory(rng, draw);
    const double T = tr.duration();
    const double current = 0.01 * trial - 2.0;
    const YawProfile yaw(tr, policy, current);
    ASSERT_FALSE(yaw.holds().empty()) << "trial " << trial;
    EXPECT_EQ(yaw.holds().back().end, HUGE_VAL) << "trial " << trial;  // ends at rest, held past T
    for (const auto& hold : yaw.holds()) {
      EXPECT_LE(hold.begin, hold.end);
      if (hold.begin == 0.0) {
        EXPECT_EQ(hold.yaw, current) << "trial " << trial;  // a hovering start holds the current yaw
      } else {
        // Entered at the threshold, holding the direction of travel there.
        EXPECT_NEAR(HorizontalSpeed(tr, hold.begin), vmin, 1e-7) << "trial " << trial;
        const Vec3 v = tr.Velocity(hold.begin);
        EXPECT_NEAR(AngleDiff(hold.yaw, std::atan2(v.y(), v.x())), 0.0, 1e-12);
      }
      if (hold.end <= T) {
        EXPECT_NEAR(HorizontalSpeed(tr, hold.end), vmin, 1e-7) << "trial " << trial;
      }
    }
    (yaw.holds().front().begin == 0.0 ? start_held : start_free) += 1;
    for (int i = 0; i <= 2000; ++i) {
      const double t = T * i / 2000.0;
      const double speed = HorizontalSpeed(tr, t);
      if (speed < vmin - 1e-6) {
        EXPECT_TRUE(Held(yaw, t)) << "trial " << trial << " t " << t;
      } else if (speed > vmin + 1e-6) {
        EXPECT_FALSE(Held(yaw, t)) << "trial " << trial << " t " << t;
      }
      double psi, rate;
      yaw.Evaluate(tr, t, &psi, &rate);
      if (Held(yaw, t)) {
        EXPECT_EQ(rate, 0.0);
      }
    }
  }
  EXPECT_GT(start_held, 100);
  EXPECT_GT(start_free, 100);
}

TEST(VelocityYaw, ZeroThresholdNeverHolds) {
  const Trajectory tr = Trajectory::MinJerk(Vec3(0, 0, 1), Vec3(1, 0.5, 0), Vec3::Zero(), Vec3(4, 0, 1), 3.0);
  const YawProfile yaw(tr, FaceVelocity(0.0), 0.0);
  EXPECT_TRUE(yaw.holds().empty());
  EXPECT_EQ(yaw.lane_params()[0], 0.0);
  EXPECT_EQ(yaw.lane_params()[1], 0.0);
}

// ω from EvaluateFlat with the velocity yaw against vee(Rᵀ Ṙ) of its attitude: the body rates
// include the yaw's rate, which differs from the goal rule's along the same trajectory.
TEST(VelocityYaw, BodyRatesSeeTheVelocityYaw) {
  std::mt19937_64 rng(54);
  const Vec3 goal(15.0, 8.0, 1.5);
  const double h = 2e-6;
  double worst = 0.0, yaw_rate_seen = 0.0;
  for (int i = 0; i < 200; ++i) {
    const Trajectory tr = testing::RandomTrajectory(rng);
    const YawProfile yaw(tr, FaceVelocity(), 0.3);
    const YawProfile facing_goal(tr, goal, 0.3);
    for (int k = 1; k < 10; ++k) {
      const double t = tr.duration() * k / 10.0;
      if (Held(yaw, t - h) || Held(yaw, t + h) || HorizontalSpeed(tr, t) < 2.0 * kDefaultYawMinSpeed) continue;
      const FlatState s = EvaluateFlat(tr, yaw, t);
      if (s.thrust < 1.0) continue;  // near free fall the attitude is ill-defined
      // The body x axis points along the horizontal velocity.
      const Vec3 v = s.velocity;
      EXPECT_GT(s.R_WB.col(0).dot(Vec3(v.x(), v.y(), 0.0)), 0.0);
      EXPECT_NEAR(s.R_WB.col(1).dot(Vec3(v.x(), v.y(), 0.0)), 0.0, 1e-9 * v.norm());
      const Mat3 Rm = EvaluateFlat(tr, yaw, t - h).R_WB, Rp = EvaluateFlat(tr, yaw, t + h).R_WB;
      const Mat3 W = s.R_WB.transpose() * (Rp - Rm) / (2.0 * h);
      const Vec3 fd = Vee(0.5 * (W - W.transpose()));
      const double err = (fd - s.omega).norm();
      worst = std::max(worst, err);
      EXPECT_LT(err, 1e-5 * std::max(1.0, s.omega.norm())) << "seed 54 trial " << i << " t " << t;
      yaw_rate_seen = std::max(yaw_rate_seen, std::fabs(s.yaw_rate - EvaluateFlat(tr, facing_goal, t).yaw_rate));
    }
  }
  EXPECT_GT(yaw_rate_seen, 0.5);  // the two rules differ, so the check above is not the goal rule's
  std::printf("worst body-rate error vs finite differences (velocity yaw): %.3g rad/s\n", worst);
  RecordProperty("worst_rate_error", std::to_string(worst));
}

// --- the aware rule: a sampled end yaw, reached by the rest-to-rest quintic blend -------------

YawPolicy Aware() {
  YawPolicy p;
  p.mode = YawMode::kAware;
  return p;
}

// ψ(0) = ψ₀, ψ(T) = ψ_T (mod 2π) by the short way round, ψ̇(0) = ψ̇(T) = 0, the peak rate
// 1.875 |Δ|/T at T/2, and the yaw stays at ψ_T past T; never held.
TEST(AwareYaw, BlendsFromTheCurrentYawToTheEndYawTheShortWayRound) {
  const Trajectory tr = Trajectory::MinJerk(Vec3(0, 0, 1), Vec3(1, 0, 0), Vec3::Zero(), Vec3(3, 1, 1), 2.0);
  for (const auto& [psi0, psi_end, delta] : {std::tuple{0.3, 1.3, 1.0}, std::tuple{3.0, -3.0, 2.0 * M_PI - 6.0},
                                             std::tuple{-1.0, -1.0 + 7.0 * M_PI, M_PI}, std::tuple{0.5, 0.5, 0.0}}) {
    const YawProfile yaw(tr, Aware(), psi0, AwareEndYaw(psi0, psi_end));
    EXPECT_TRUE(yaw.holds().empty());
    // From rest: c = (ψ₀, 0, 0, 10Δ/T³, −15Δ/T⁴, 6Δ/T⁵), the blend ψ₀ + Δ b(t/T).
    const auto c = yaw.lane_params();
    EXPECT_EQ(c[0], psi0);
    EXPECT_EQ(c[1], 0.0);
    EXPECT_EQ(c[2], 0.0);
    EXPECT_NEAR(c[3] * 8.0, 10.0 * delta, 1e-12) << psi0 << " → " << psi_end;
    EXPECT_NEAR(c[4] * 16.0, -15.0 * delta, 1e-12);
    EXPECT_NEAR(c[5] * 32.0, 6.0 * delta, 1e-12);
    double psi, rate;
    yaw.Evaluate(tr, 0.0, &psi, &rate);
    EXPECT_EQ(psi, psi0);
    EXPECT_EQ(rate, 0.0);
    yaw.Evaluate(tr, 2.0, &psi, &rate);
    EXPECT_NEAR(AngleDiff(psi, psi_end), 0.0, 1e-12);
    EXPECT_EQ(rate, 0.0);
    yaw.Evaluate(tr, 1.0, &psi, &rate);
    EXPECT_NEAR(rate, kYawBlendPeakRate * delta / 2.0, 1e-12);
    EXPECT_NEAR(psi, psi0 + 0.5 * delta, 1e-12);
    yaw.Evaluate(tr, 2.5, &psi, &rate);  // past T
    EXPECT_NEAR(AngleDiff(psi, psi_end), 0.0, 1e-12);
    EXPECT_EQ(rate, 0.0);
  }
  // The end yaw itself is taken as given, not modulo 2π: a rest keeps the turn being flown.
  double end_yaw, end_rate;
  YawProfile(tr, Aware(), 0.0, 4.0).Evaluate(tr, 2.0, &end_yaw, &end_rate);
  EXPECT_NEAR(end_yaw, 4.0, 1e-12);
  // No end yaw: no turn.
  const YawProfile still(tr, Aware(), 0.7);
  double psi, rate;
  still.Evaluate(tr, 1.3, &psi, &rate);
  EXPECT_EQ(psi, 0.7);
  EXPECT_EQ(rate, 0.0);
  EXPECT_NEAR(WrapAngle(M_PI), M_PI, 1e-15);
  EXPECT_NEAR(WrapAngle(-M_PI), M_PI, 1e-15);
  EXPECT_NEAR(WrapAngle(5.0 * M_PI / 2.0), M_PI / 2.0, 1e-12);
}

// Bellman for the yaw: started with a rate and an acceleration, the profile's rest from any t,
// rebuilt from its own (ψ, ψ̇, ψ̈) at t to the same end yaw over T − t, is the same motion; and
// without an end yaw the end is left free, where the jerk integral is smallest (as a stop's).
TEST(AwareYaw, TheRestFromAnyTimeIsTheSameYaw) {
  std::mt19937_64 rng(58);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI), rate(-1.5, 1.5), acc(-2.0, 2.0);
  double worst = 0.0;
  for (int i = 0; i < 200; ++i) {
    const Trajectory tr = testing::RandomTrajectory(rng);
    const double T = tr.duration();
    // One draw per statement: the order of evaluation of arguments is unspecified.
    const double end = (i % 4 == 0) ? std::numeric_limits<double>::quiet_NaN() : angle(rng);
    const double psi_start = angle(rng);
    const double rate_start = rate(rng);
    const double acc_start = acc(rng);
    const YawProfile yaw(tr, Aware(), {psi_start, rate_start, acc_start}, end);
    const double t0 = T * (0.1 + 0.8 * (i % 9) / 8.0);
    double psi0, rate0;
    yaw.Evaluate(tr, t0, &psi0, &rate0);
    const Trajectory rest_tr = Trajectory::MinJerk(tr.Position(t0), tr.Velocity(t0), tr.Acceleration(t0),
                                                   tr.Position(T), T - t0);
    // The rest's end yaw: the profile's own end, literally (the rest of a turn that has gone more
    // than π past the wrap keeps turning the same way), or free again.
    double psi_T, unused;
    yaw.Evaluate(tr, T, &psi_T, &unused);
    // StateAt is Evaluate and YawAcceleration at once, to the bit.
    const core::YawState at_t0 = yaw.StateAt(tr, t0);
    EXPECT_EQ(at_t0.angle, psi0);
    EXPECT_EQ(at_t0.rate, rate0);
    EXPECT_EQ(at_t0.acceleration, yaw.YawAcceleration(t0));
    const YawProfile rest(rest_tr, Aware(), at_t0, std::isnan(end) ? end : psi_T);
    for (int k = 0; k <= 20; ++k) {
      const double s = (T - t0) * k / 20.0;
      double a, ra, b, rb;
      yaw.Evaluate(tr, t0 + s, &a, &ra);
      rest.Evaluate(rest_tr, s, &b, &rb);
      worst = std::max({worst, std::fabs(a - b), std::fabs(ra - rb)});
    }
  }
  EXPECT_LT(worst, 1e-8);
  std::printf("aware yaw: rest against the profile itself, worst %.3g\n", worst);
  // The free end is where the jerk integral of the yaw is smallest: nearby end yaws cost more.
  const Trajectory tr = Trajectory::MinJerk(Vec3(0, 0, 1), Vec3::Zero(), Vec3::Zero(), Vec3(2, 0, 1), 1.6);
  const YawProfile free_end(tr, Aware(), {0.2, 1.0, -0.5});
  double end, unused;
  free_end.Evaluate(tr, 1.6, &end, &unused);
  EXPECT_NEAR(end, 0.2 + 0.8 * 1.0 + 1.6 * 1.6 / 12.0 * -0.5, 1e-12);
  const auto jerk_integral = [](const YawProfile& y) {
    const auto c = y.lane_params();  // the yaw's jerk: 6 c3 + 24 c4 t + 60 c5 t^2
    double sum = 0.0;
    for (int k = 0; k < 1000; ++k) {
      const double t = 1.6 * (k + 0.5) / 1000.0, j = 6 * c[3] + 24 * c[4] * t + 60 * c[5] * t * t;
      sum += j * j * 1.6 / 1000.0;
    }
    return sum;
  };
  for (const double d : {-0.05, 0.05})
    EXPECT_GT(jerk_integral(YawProfile(tr, Aware(), {0.2, 1.0, -0.5}, end + d)), jerk_integral(free_end));
}

// ψ̇ against central differences of ψ, and the body rates it implies against finite
// differences of the attitude, over random trajectories and end yaws.
TEST(AwareYaw, RatesMatchFiniteDifferences) {
  std::mt19937_64 rng(57);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI);
  const double h = 2e-6;
  double worst_yaw = 0.0, worst_body = 0.0, max_yaw_rate = 0.0;
  for (int i = 0; i < 200; ++i) {
    const Trajectory tr = testing::RandomTrajectory(rng);
    // One draw per statement: the order of evaluation of arguments is unspecified.
    const double psi0 = angle(rng);
    const double psi_end = angle(rng);
    const YawProfile yaw(tr, Aware(), psi0, AwareEndYaw(psi0, psi_end));
    for (int k = 1; k < 10; ++k) {
      const double t = tr.duration() * k / 10.0;
      double psi, rate, psi_m, psi_p, unused;
      yaw.Evaluate(tr, t, &psi, &rate);
      yaw.Evaluate(tr, t - h, &psi_m, &unused);
      yaw.Evaluate(tr, t + h, &psi_p, &unused);
      const double fd = AngleDiff(psi_p, psi_m) / (2.0 * h);
      worst_yaw = std::max(worst_yaw, std::fabs(fd - rate) / std::max(1.0, std::fabs(rate)));
      max_yaw_rate = std::max(max_yaw_rate, std::fabs(rate));
      const FlatState s = EvaluateFlat(tr, yaw, t);
      if (s.thrust < 1.0) continue;
      const Mat3 Rm = EvaluateFlat(tr, yaw, t - h).R_WB, Rp = EvaluateFlat(tr, yaw, t + h).R_WB;
      const Mat3 W = s.R_WB.transpose() * (Rp - Rm) / (2.0 * h);
      const Vec3 fd_omega = Vee(0.5 * (W - W.transpose()));
      const double err = (fd_omega - s.omega).norm();
      worst_body = std::max(worst_body, err / std::max(1.0, s.omega.norm()));
      EXPECT_LT(err, 1e-5 * std::max(1.0, s.omega.norm())) << "seed 57 trial " << i << " t " << t;
    }
  }
  EXPECT_LT(worst_yaw, 1e-5);
  EXPECT_GT(max_yaw_rate, 0.5);  // the yaw does turn
  std::printf("aware yaw: worst yaw-rate error %.3g, worst body-rate error %.3g vs finite differences\n", worst_yaw,
              worst_body);
}

}  // namespace
}  // namespace paplan::core
