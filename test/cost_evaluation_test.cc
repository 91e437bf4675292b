// Tests of scheduler/cost_evaluation.cc, the engine behind `paplan cost`: c_speed against SPEC
// §7's formula on the trajectory's end points, the samples against SPEC §6's count, the yaw0 of
// a spec, and every backend against the float64 reference evaluation of the same scenario.
#include "paplan/scheduler/cost_evaluation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace paplan::scheduler {
namespace {

// A 640×480 camera facing +x from a body at the origin, 150 features on a wall at x = 6 m, and
// 12 seeded candidates towards it (some starting in motion, some with a yaw0).
core::CostScenario Scenario() {
  core::CostScenario sc;
  sc.camera.width = 640;
  sc.camera.height = 480;
  sc.camera.fx = sc.camera.fy = 386.0;
  sc.camera.cx = 320.0;
  sc.camera.cy = 240.0;
  sc.goal = core::Vec3(12.0, 0.0, 1.2);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 150; ++i) sc.features.emplace_back(6.0 + 0.2 * u(rng), 3.0 * u(rng), 1.2 + 1.5 * u(rng));
  for (int i = 0; i < 12; ++i) {
    core::CandidateSpec c;
    c.p0 = core::Vec3(0.0, 0.0, 1.2);
    c.v0 = core::Vec3(i % 3 == 0 ? 1.0 : 0.0, 0.2 * u(rng), 0.0);
    c.pf = core::Vec3(2.0 + 1.5 * (u(rng) + 1.0), 1.5 * u(rng), 1.2 + 0.5 * u(rng));
    c.T = 1.0 + 1.5 * (u(rng) + 1.0);
    if (i % 4 == 1) {
      c.has_yaw0 = true;
      c.yaw0 = 0.3 * u(rng);
    }
    sc.candidates.push_back(c);
  }
  return sc;
}

TEST(CostEvaluation, SpeedCostIsTheSpecFormulaAndSamplesTheSpecCount) {
  const core::CostScenario sc = Scenario();
  const auto costs = EvaluateCostScenario(sc);
  ASSERT_EQ(costs.size(), sc.candidates.size());
  for (std::size_t i = 0; i < costs.size(); ++i) {
    const core::CandidateSpec& s = sc.candidates[i];
    // SPEC §7: c_speed = −(‖g − s(0)‖ − ‖g − s(T)‖) / T, on the spec's own end points.
    const double expected = -((sc.goal - s.p0).norm() - (sc.goal - s.pf).norm()) / s.T;
    EXPECT_NEAR(costs[i].c_speed, expected, 1e-12 * std::max(1.0, std::fabs(expected))) << "candidate " << i;
    // SPEC §6: N = max(1, ceil(T / Δt)) samples at t_j = j T / N.
    const int n = std::max(1, static_cast<int>(std::ceil(s.T / sc.perception.sample_dt - 1e-9)));
    ASSERT_EQ(static_cast<int>(costs[i].samples.size()), n) << "candidate " << i;
    EXPECT_NEAR(costs[i].samples.back().t, s.T, 1e-12);
    EXPECT_TRUE(std::isfinite(costs[i].c_perc)) << "candidate " << i;
  }
}

TEST(CostEvaluation, AYaw0OnlyMattersInsideTheHoldRadius) {
  core::CostScenario sc = Scenario();
  sc.candidates.resize(1);
  sc.candidates[0].v0 = core::Vec3::Zero();
  core::CostScenario turned = sc;
  turned.candidates[0].has_yaw0 = true;
  turned.candidates[0].yaw0 = 0.4;
  // Outside the hold radius the yaw faces the goal whatever yaw0 says (SPEC §3).
  sc.yaw_hold_radius = turned.yaw_hold_radius = 0.0;
  EXPECT_EQ(EvaluateCostScenario(sc)[0].c_perc, EvaluateCostScenario(turned)[0].c_perc);
  // Starting inside it (a radius beyond the whole flight), the held yaw0 changes what is seen.
  sc.yaw_hold_radius = turned.yaw_hold_radius = 100.0;
  EXPECT_NE(EvaluateCostScenario(sc)[0].c_perc, EvaluateCostScenario(turned)[0].c_perc);
}

TEST(CostEvaluation, EveryBackendMatchesTheFloat64ReferenceOfTheSameScenario) {
  const core::CostScenario sc = Scenario();
  const auto reference = EvaluateCostScenario(sc);
  for (const kernels::Backend b : {kernels::Backend::kScalar, kernels::Backend::kSimd, kernels::Backend::kCuda}) {
    if (!kernels::CheckBackend(b).ok()) continue;  // CUDA where a device is
    SCOPED_TRACE(kernels::ToString(b));
    auto engine = kernels::MakePerceptionEngine(b).value();
    const auto costs = EvaluateCostScenario(sc, *engine).value();
    ASSERT_EQ(costs.size(), reference.size());
    for (std::size_t i = 0; i < costs.size(); ++i) {
      EXPECT_NEAR(costs[i].c_perc, reference[i].c_perc, 1e-4 * reference[i].c_perc) << "candidate " << i;
      EXPECT_NEAR(costs[i].c_speed, reference[i].c_speed, 1e-12) << "candidate " << i;
      EXPECT_EQ(costs[i].samples.size(), reference[i].samples.size()) << "candidate " << i;
    }
  }
}

TEST(CostEvaluation, AnInvalidSceneIsTheEnginesError) {
  core::CostScenario sc = Scenario();
  sc.camera.fx = -1.0;
  auto engine = kernels::MakePerceptionEngine(kernels::Backend::kScalar).value();
  EXPECT_FALSE(EvaluateCostScenario(sc, *engine).ok());
}

}  // namespace
}  // namespace paplan::scheduler
