// Tests of tools/sim_planner.cc, the product's planner behind the simulator's PlannerFn: what it
// adds to a `planner` object (the worlds' floor, a deterministic count), its errors, the fault
// response label, and the PlannerFn's contract (a plan starts at the estimate, a new flight at
// frame 0 starts afresh, the same request gives the same plan).
#include "sim_planner.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "testing/depth_scenes.h"

namespace paplan::tools {
namespace {

SimPlannerOptions Resolve(const char* text) { return ResolveSimPlanner(nlohmann::json::parse(text)).value(); }

TEST(SimPlanner, AddsTheWorldsFloorAndADeterministicCountUnlessTheyAreGiven) {
  const SimPlannerOptions d = Resolve("{}");
  EXPECT_EQ(d.config.profile, core::Profile::kFlight);
  EXPECT_TRUE(d.config.has_floor);
  EXPECT_EQ(d.config.z_floor, kSimMinHeightM);
  EXPECT_EQ(d.config.candidates, kSimCandidates);
  EXPECT_EQ(Resolve(R"({"candidates": 500})").config.candidates, 500);
  const SimPlannerOptions budget = Resolve(R"({"budget_ms": 60})");
  EXPECT_EQ(budget.config.candidates, 0);
  EXPECT_EQ(budget.config.budget_ms, 60.0);
  EXPECT_FALSE(Resolve(R"({"z_floor": null})").config.has_floor);
  const SimPlannerOptions floor = Resolve(R"({"z_floor": 0.2})");
  EXPECT_TRUE(floor.config.has_floor);
  EXPECT_EQ(floor.config.z_floor, 0.2);
  EXPECT_EQ(Resolve(R"({"profile": "paper"})").config.profile, core::Profile::kPaper);
}

TEST(SimPlanner, ErrorsNameTheFieldUnderItsPath) {
  const auto seed = ResolveSimPlanner(nlohmann::json::parse(R"({"seed": 3})"));
  ASSERT_FALSE(seed.ok());
  EXPECT_EQ(seed.status().message().rfind("planner.seed: ", 0), 0u) << seed.status().message();
  const auto bad = ResolveSimPlanner(nlohmann::json::parse(R"({"v_max": -1})"), "config");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().message().rfind("config.v_max: ", 0), 0u) << bad.status().message();
  EXPECT_FALSE(ResolveSimPlanner(nlohmann::json::parse(R"({"no_such_option": 1})")).ok());
}

TEST(SimPlanner, TheFaultResponseJoinsItsPartsInTheContractsOrder) {
  scheduler::StepResult step;
  EXPECT_EQ(FaultResponse(step), "");
  step.faults.reject_reason = "t: before the last";
  step.faults.gap = true;
  step.faults.off_track = true;
  step.rebased = true;
  step.faults.vio_lost = true;
  step.faults.depth_blind = true;
  step.faults.starved = true;
  EXPECT_EQ(FaultResponse(step), "rejected+gap+off_track+rebased+vio_lost+depth_blind+starved");
  scheduler::StepResult two;
  two.faults.starved = true;
  two.faults.gap = true;
  EXPECT_EQ(FaultResponse(two), "gap+starved");
}

TEST(SimPlanner, TheFlightFollowsThePlannersYawRuleAndDepthPolicy) {
  SimPlannerOptions o = Resolve(R"({"yaw_mode": "velocity", "invalid_depth": "occupied"})");
  sim::SimOptions sim;
  FollowPlanner(o.config, &sim);
  EXPECT_EQ(sim.yaw_mode, core::YawMode::kFaceVelocity);
  EXPECT_EQ(sim.depth_policy.invalid, o.config.depth.invalid);
  EXPECT_EQ(sim.depth_policy.invalid, core::InvalidDepthPolicy::kOccupied);
}

// A vehicle at rest 1.5 m up, facing +x towards a wall at 8 m with landmarks on it.
sim::PlanRequest Request(int frame) {
  sim::PlanRequest req;
  req.frame = frame;
  req.time_s = frame / 15.0;
  req.depth_camera = testing::RappidsPlanningCamera();
  req.depth = testing::SceneFromFunction(req.depth_camera, [](int, int) { return 8.0f; });
  req.estimated_state.p = core::Vec3(0.0, 0.0, 1.5);
  req.goal = core::Vec3(6.0, 0.0, 1.5);
  for (int i = -4; i <= 4; ++i)
    for (int j = -3; j <= 3; ++j) req.vio_landmarks.emplace_back(8.0, 0.5 * i, 1.5 + 0.4 * j);
  req.k_perc = 30.0;
  req.seed = 11;
  return req;
}

TEST(SimPlanner, APlanStartsAtTheEstimateAndTheSameFlightGivesTheSamePlan) {
  const SimPlannerOptions o = Resolve(R"({"candidates": 300})");
  sim::PlannerFn first = MakeSimPlanner(o);
  const sim::PlanResult a = first(Request(0));
  ASSERT_TRUE(a.ok) << a.status;
  EXPECT_EQ(a.status, "ok");
  EXPECT_EQ(a.response, "");
  EXPECT_LT((a.trajectory.Position(0.0) - Request(0).estimated_state.p).norm(), 1e-12);
  EXPECT_GT(a.trajectory.Position(a.trajectory.duration()).x(), 0.5);  // towards the goal
  // Another planner on the same request, and the first one again at frame 0 (a new flight):
  // the same plan, bit for bit.
  const sim::PlanResult b = MakeSimPlanner(o)(Request(0));
  sim::PlanRequest next = Request(1);
  (void)first(next);
  const sim::PlanResult again = first(Request(0));
  for (const sim::PlanResult* r : {&b, &again}) {
    ASSERT_TRUE(r->ok);
    EXPECT_EQ(r->trajectory.Position(r->trajectory.duration()), a.trajectory.Position(a.trajectory.duration()));
    EXPECT_EQ(r->trajectory.duration(), a.trajectory.duration());
  }
}

// The PlannerFn is a stateful step, as the ROS node's session is: it keeps what it chose as its
// incumbent, re-checks it on the next frame from where it planned it, and notices an estimate
// that has left it (its off-track rule, docs/safety.md), without the simulator handing anything
// back. An estimate on the plan gives no fault response; one 1 m off it is off track and
// re-planned from there.
TEST(SimPlanner, ItKeepsItsOwnIncumbentAndNoticesAnEstimateThatLeftIt) {
  const SimPlannerOptions o = Resolve(R"({"candidates": 300})");
  for (const double off_m : {0.0, 1.0}) {
    SCOPED_TRACE(off_m);
    sim::PlannerFn plan = MakeSimPlanner(o);
    const sim::PlanResult first = plan(Request(0));
    ASSERT_TRUE(first.ok) << first.status;
    sim::PlanRequest next = Request(1);
    const double t = next.time_s;
    next.estimated_state.p = first.trajectory.Position(t) + core::Vec3(0.0, off_m, 0.0);
    next.estimated_state.v = first.trajectory.Velocity(t);
    next.estimated_state.a = first.trajectory.Acceleration(t);
    const sim::PlanResult second = plan(next);
    if (off_m == 0.0) {
      EXPECT_EQ(second.response, "");
      EXPECT_TRUE(second.status == "kept" || second.status == "ok") << second.status;
    } else {
      EXPECT_NE(second.response.find("off_track"), std::string::npos) << second.response;
    }
    if (second.ok) {
      EXPECT_LT((second.trajectory.Position(0.0) - next.estimated_state.p).norm(), 1e-12);
    }
  }
}

}  // namespace
}  // namespace paplan::tools
