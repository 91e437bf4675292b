#include "paplan/core/config.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "paplan/core/json_reader.h"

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

TEST(PlannerConfig, DefaultsAreTheSpecTable) {
  const auto c = ParsePlannerConfig(json::object());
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
      "depth_range": [1, 3], "T_range": [0.5, 2], "sample_dt": 0.1, "min_visible_features": 8})"));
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

TEST(PlannerConfig, YawModeDefaultsToTheGoalAndReadsVelocity) {
  const auto d = ParsePlannerConfig(json::object());
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->yaw_mode, YawMode::kFaceGoal);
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

TEST(JsonReader, ReportsInvalidJsonWithItsPosition) {
  const auto j = ParseJsonText("{\"a\": 1,\n \"b\": }", "scene.json");
  ASSERT_FALSE(j.ok());
  EXPECT_EQ(j.status().message().rfind("scene.json: invalid JSON", 0), 0u) << j.status().message();
  EXPECT_NE(j.status().message().find("line 2"), std::string::npos) << j.status().message();
}

TEST(JsonReader, KeepsNaNInsideStringsAsText) {
  const auto j = ParseJsonText(R"({"name": "NaN Infinity", "x": NaN})", "t");
  ASSERT_TRUE(j.ok());
  EXPECT_EQ((*j)["name"], "NaN Infinity");
  const JsonObject o(*j, "root");
  try {
    (void)o.Number("x");
    FAIL() << "NaN accepted";
  } catch (const FieldError& e) {
    EXPECT_EQ(std::string(e.what()), "root.x: expected a number, got NaN");
  }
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

}  // namespace
}  // namespace paplan::core
