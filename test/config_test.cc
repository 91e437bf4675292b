#include "paplan/core/config.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "paplan/core/json_text.h"

namespace paplan::core {
namespace {

using nlohmann::json;

json Parse(const std::string& text) {
  auto j = ParseJsonText(text, "test");
  EXPECT_TRUE(j.ok()) << j.status().message();
  return j.ok() ? *j : json();
}

// Expects an error whose message starts with the given field name.
void ExpectFieldError(const Status& s, const std::string& field) {
  ASSERT_FALSE(s.ok()) << "expected an error about " << field;
  EXPECT_EQ(s.message().rfind(field, 0), 0u) << s.message();
  EXPECT_EQ(s.message().find('\n'), std::string::npos) << "one line: " << s.message();
}

// The paper profile is SPEC §10's table (planner_options_test.cc checks it value by value, and
// the flight profile against it).
TEST(PlannerConfig, DefaultsAreTheSpecTable) {
  const auto c = ParsePlannerConfig(Parse(R"({"profile": "paper"})"));
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->k_perc, 100.0);
  EXPECT_EQ(c->radius_true, 0.26);
  EXPECT_EQ(c->radius_plan, 0.46);
  EXPECT_EQ(c->min_check_depth, 1.0);
  EXPECT_EQ(c->depth.invalid, InvalidDepthPolicy::kOccupied);
  EXPECT_EQ(c->depth.invalid_depth_m, 0.5);
  EXPECT_EQ(c->depth.max_range_m, 20.0);
  EXPECT_EQ(c->limits.f_min, 5.0);
  EXPECT_EQ(c->limits.f_max, 30.0);
  EXPECT_EQ(c->limits.w_max, 20.0);
  EXPECT_EQ(c->v_max, 5.0);
  EXPECT_EQ(c->sampling.depth_min, 1.5);
  EXPECT_EQ(c->sampling.depth_max, 4.0);
  EXPECT_EQ(c->sampling.T_min, 1.0);
  EXPECT_EQ(c->sampling.T_max, 4.0);
  EXPECT_EQ(c->goal_tolerance, 0.3);
  EXPECT_TRUE(c->prune);
  EXPECT_TRUE(c->safety_net);
  EXPECT_EQ(c->goal_candidates, 8);
  EXPECT_FALSE(c->has_floor);
  EXPECT_DOUBLE_EQ(c->perception.sample_dt, 1.0 / 15.0);
  EXPECT_EQ(c->perception.min_visible_features, 6);
}

TEST(PlannerConfig, ReadsEveryOverride) {
  const auto c = ParsePlannerConfig(Parse(R"({"k_perc": 0, "seed": 42, "threads": 2, "candidates": 500,
      "prune": false, "safety_net": false, "invalid_depth": "max_range", "v_max": 3.5, "z_floor": 0.2,
      "depth_range": [1, 3], "T_range": [0.5, 2], "sample_dt": 0.1, "min_visible_features": 8,
      "memory_keep_cleared": false, "radius_true": 0.2})"));
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->k_perc, 0.0);
  EXPECT_EQ(c->seed, 42u);
  EXPECT_EQ(c->candidates, 500);
  EXPECT_FALSE(c->prune);
  EXPECT_FALSE(c->safety_net);
  EXPECT_EQ(c->depth.invalid, InvalidDepthPolicy::kMaxRange);
  EXPECT_EQ(c->v_max, 3.5);
  EXPECT_TRUE(c->has_floor);
  EXPECT_EQ(c->z_floor, 0.2);
  EXPECT_EQ(c->sampling.depth_max, 3.0);
  EXPECT_EQ(c->sampling.T_min, 0.5);
  EXPECT_EQ(c->perception.min_visible_features, 8);
  EXPECT_FALSE(c->memory.keep_cleared);
  EXPECT_FALSE(c->memory_config().keep_cleared);
  EXPECT_EQ(c->memory_config().radius_true, 0.2);  // the memory's cleared balls hold the true radius
}

TEST(PlannerConfig, ErrorsNameTheField) {
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"v_max": -1})")).status(), "planner.v_max");
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"k_perc": "high"})")).status(), "planner.k_perc");
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"safety_net": 1})")).status(), "planner.safety_net");
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"goal_candidates": 65})")).status(), "planner.goal_candidates");
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"goal_candidates": -1})")).status(), "planner.goal_candidates");
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"invalid_depth": "maybe"})")).status(), "planner.invalid_depth");
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"depth_range": [3]})")).status(), "planner.depth_range");
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"T_range": [4, 1]})")).status(), "planner.T_range");
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"candidates": 10, "budget_ms": 50})")).status(), "planner.budget_ms");
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"candidates": 2.5})")).status(), "planner.candidates");
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"radius_plan": 0.1})")).status(), "planner.radius_plan");
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"v_maxx": 1})")).status(), "planner.v_maxx");
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"f_max": NaN})")).status(), "planner.f_max");
  ExpectFieldError(ParsePlannerConfig(Parse("[]")).status(), "planner");
}

TEST(PlannerConfig, YawModeIsTheProfilesAndReadsVelocity) {
  const auto d = ParsePlannerConfig(json::object());
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->yaw_mode, YawMode::kAware);  // the flight profile's
  const auto paper = ParsePlannerConfig(Parse(R"({"profile": "paper"})"));
  ASSERT_TRUE(paper.ok());
  EXPECT_EQ(paper->yaw_mode, YawMode::kFaceGoal);  // SPEC §3
  const auto v = ParsePlannerConfig(Parse(R"({"yaw_mode": "velocity", "yaw_hold_radius": 0.5})"));
  ASSERT_TRUE(v.ok()) << v.status().message();
  EXPECT_EQ(v->yaw_mode, YawMode::kFaceVelocity);
  const YawPolicy p = v->yaw_policy(Vec3(1, 2, 3));
  EXPECT_EQ(p.mode, YawMode::kFaceVelocity);
  EXPECT_EQ(p.goal, Vec3(1, 2, 3));
  EXPECT_EQ(p.hold_radius, 0.5);
  const auto g = ParsePlannerConfig(Parse(R"({"yaw_mode": "goal"})"));
  ASSERT_TRUE(g.ok());
  EXPECT_EQ(g->yaw_policy(Vec3::Zero()).mode, YawMode::kFaceGoal);
  const Status bad = ParsePlannerConfig(Parse(R"({"yaw_mode": "heading"})")).status();
  ExpectFieldError(bad, "planner.yaw_mode");
  EXPECT_NE(bad.message().find("heading"), std::string::npos) << bad.message();
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"yaw_mode": 1})")).status(), "planner.yaw_mode");
}

TEST(PlannerConfig, FlightSamplingAndRoomToRestAreOffInThePaperProfileAndReadTheirValues) {
  const auto d = ParsePlannerConfig(Parse(R"({"profile": "paper"})"));
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->sampling.attitude, SamplingAttitude::kBody);  // SPEC §2
  EXPECT_EQ(d->sampling.altitude_band, 0.0);
  EXPECT_EQ(d->rest_clearance, 0.0);
  EXPECT_EQ(d->rest_cost, 10.0);
  const auto c = ParsePlannerConfig(
      Parse(R"({"sampling_attitude": "level", "altitude_band": 0.6, "rest_clearance": 0.4, "rest_cost": 3})"));
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->sampling.attitude, SamplingAttitude::kLevel);
  EXPECT_EQ(c->sampling.altitude_band, 0.6);
  EXPECT_EQ(c->rest_clearance, 0.4);
  EXPECT_EQ(c->rest_cost, 3.0);
  const Status bad = ParsePlannerConfig(Parse(R"({"sampling_attitude": "gimbal"})")).status();
  ExpectFieldError(bad, "planner.sampling_attitude");
  EXPECT_NE(bad.message().find("gimbal"), std::string::npos) << bad.message();
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"altitude_band": -1})")).status(), "planner.altitude_band");
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"altitude_band": "wide"})")).status(), "planner.altitude_band");
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"rest_clearance": -0.1})")).status(), "planner.rest_clearance");
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"rest_cost": -1})")).status(), "planner.rest_cost");
}

TEST(PlannerConfig, TheTiltLimitIsTheFlightProfilesAndReadInDegrees) {
  const auto d = ParsePlannerConfig(json::object());
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->tilt_max_deg, 25.0);  // the flight profile's
  const auto paper = ParsePlannerConfig(Parse(R"({"profile": "paper"})"));
  ASSERT_TRUE(paper.ok());
  EXPECT_FALSE(HasTiltLimit(paper->tilt_max_rad()));  // SPEC §4 has no tilt limit
  const auto c = ParsePlannerConfig(Parse(R"({"tilt_max_deg": 30})"));
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_NEAR(c->tilt_max_rad(), 30.0 * kPi / 180.0, 1e-15);
  EXPECT_TRUE(HasTiltLimit(c->tilt_max_rad()));
  const auto none = ParsePlannerConfig(Parse(R"({"tilt_max_deg": 90})"));
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(HasTiltLimit(none->tilt_max_rad()));
  for (const char* bad : {R"({"tilt_max_deg": 0})", R"({"tilt_max_deg": 91})", R"({"tilt_max_deg": -5})",
                          R"({"tilt_max_deg": "steep"})"})
    ExpectFieldError(ParsePlannerConfig(Parse(bad)).status(), "planner.tilt_max_deg");
}

TEST(PlannerConfig, ReadsTheAwareYawAndItsLimits) {
  const auto d = ParsePlannerConfig(json::object());
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->yaw_spread, 0.3);
  EXPECT_EQ(d->yaw_rate_max, 1.5);
  const auto c = ParsePlannerConfig(Parse(R"({"yaw_mode": "aware", "yaw_spread": 1.0, "yaw_rate_max": 2.5})"));
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->yaw_mode, YawMode::kAware);
  EXPECT_EQ(c->yaw_spread, 1.0);
  EXPECT_EQ(c->yaw_rate_max, 2.5);
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"yaw_spread": 4})")).status(), "planner.yaw_spread");  // > π
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"yaw_spread": -0.1})")).status(), "planner.yaw_spread");
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"yaw_rate_max": 0})")).status(), "planner.yaw_rate_max");
  // Not above the body-rate limit w_max.
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"w_max": 2, "yaw_rate_max": 3})")).status(), "planner.yaw_rate_max");
}

TEST(CameraConfig, RequiresIntrinsicsAndDefaultsTheRest) {
  auto c = ParseCamera(Parse(R"({"fx": 500, "fy": 500, "cx": 320, "cy": 240, "width": 640, "height": 480})"));
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->exposure_s, 0.008);
  EXPECT_LT((c->R_BC - ForwardCameraRotation()).norm(), 1e-15);
  ExpectFieldError(ParseCamera(Parse(R"({"fy": 500, "cx": 320, "cy": 240, "width": 640, "height": 480})")).status(),
                   "camera.fx");
  ExpectFieldError(ParseCamera(Parse(R"({"fx": 500, "fy": 500, "cx": 320, "cy": 240, "width": 640})")).status(),
                   "camera.height");
  ExpectFieldError(ParseCamera(Parse(R"({"fx": 500, "fy": 500, "cx": 320, "cy": 240, "width": 640, "height": 480,
                                          "R_BC": [[1,0,0],[0,1,0],[0,0,2]]})")).status(),
                   "camera.R_BC");
  ExpectFieldError(ParseCamera(Parse(R"({"fx": 500, "fy": 500, "cx": 320, "cy": 240, "width": 640, "height": 480,
                                          "t_BC": [0, 0]})")).status(),
                   "camera.t_BC");
}

// Limits (limits.h): every bound is an error that names the field, and integers are checked on
// the JSON value itself, never after a narrowing cast.
TEST(PlannerConfig, BoundsAreErrorsNamingTheField) {
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"threads": 2000000000})")).status(), "planner.threads");
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"threads": 4294967298})")).status(), "planner.threads");
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"candidates": 18446744073709551615})")).status(),
                   "planner.candidates");
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"sample_dt": 1e-6})")).status(), "planner.sample_dt");
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"T_range": [1, 1e8]})")).status(), "planner.T_range");
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"depth_range": [1e-6, 1e300]})")).status(), "planner.depth_range");
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"budget_ms": 1e300})")).status(), "planner.budget_ms");
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"radius_true": 1e-9, "radius_plan": 0.46})")).status(),
                   "planner.radius_true");
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"v_max": 1e9})")).status(), "planner.v_max");
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"min_visible_features": 100000})")).status(),
                   "planner.min_visible_features");
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"goal_candidates": 4294967297})")).status(),
                   "planner.goal_candidates");
  // At the bound itself: T_max / sample_dt samples exactly.
  const auto c = ParsePlannerConfig(Parse(R"({"T_range": [1, 4], "sample_dt": 0.02, "threads": 256})"));
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->threads, 256);
}

TEST(PlannerConfig, SeedTakesEveryUnsigned64BitValue) {
  const auto c = ParsePlannerConfig(Parse(R"({"seed": 18446744073709551615})"));
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->seed, 18446744073709551615ull);
  ExpectFieldError(ParsePlannerConfig(Parse(R"({"seed": -1})")).status(), "planner.seed");
}

TEST(CameraConfig, SizeBeyondTheLimitIsNotNarrowed) {
  // 2^32 + 160 would read as 160 through an int.
  ExpectFieldError(
      ParseCamera(Parse(R"({"fx": 500, "fy": 500, "cx": 320, "cy": 240, "width": 4294967456, "height": 480})")).status(),
      "camera.width");
  ExpectFieldError(
      ParseCamera(Parse(R"({"fx": 500, "fy": 500, "cx": 320, "cy": 240, "width": 640, "height": 30000})")).status(),
      "camera.height");
  ExpectFieldError(
      ParseCamera(Parse(R"({"fx": 1e12, "fy": 500, "cx": 320, "cy": 240, "width": 640, "height": 480})")).status(),
      "camera.fx");
}

}  // namespace
}  // namespace paplan::core
