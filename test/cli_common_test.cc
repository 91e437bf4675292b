// Tests of tools/cli_common.cc, the JSON writers and the error contract that `paplan plan`,
// `run`, `cost` and the Python module share (SPEC §9): null for +∞, the step labels, the
// counters' names, and --backend's one-line errors.
#include "cli_common.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <string>

namespace paplan::tools {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(CliCommon, NonFiniteNumbersAreNullAndVectorsAndMatricesAreRowMajor) {
  EXPECT_EQ(NumberOrNull(1.5), nlohmann::json(1.5));
  EXPECT_TRUE(NumberOrNull(kInf).is_null());
  EXPECT_TRUE(NumberOrNull(std::nan("")).is_null());
  EXPECT_EQ(JsonVector(core::Vec3(1, 2, 3)), nlohmann::json::parse("[1.0, 2.0, 3.0]"));
  core::Mat3 m;
  m << 1, 2, 3, 4, 5, 6, 7, 8, 9;
  EXPECT_EQ(JsonMatrix(m), nlohmann::json::parse("[[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]]"));
}

TEST(CliCommon, TheChoiceCarriesTheYawOnlyUnderTheAwareRule) {
  scheduler::Choice c;
  c.pf = core::Vec3(1, 0, 0);
  c.T = 2.0;
  c.c_perc = kInf;
  c.c_tot = kInf;
  c.c_speed = -0.5;
  nlohmann::json j = ChoiceJson(c);
  EXPECT_TRUE(j["c_perc"].is_null());
  EXPECT_TRUE(j["c_tot"].is_null());
  EXPECT_EQ(j["c_speed"], -0.5);
  EXPECT_FALSE(j.contains("yaw_end"));
  c.yaw_end = 0.7;
  c.yaw0 = 0.1;
  j = ChoiceJson(c);
  EXPECT_EQ(j["yaw_end"], 0.7);
  EXPECT_EQ(j["yaw0"], 0.1);
  EXPECT_TRUE(j.contains("yaw_rate0") && j.contains("yaw_acc0"));
}

TEST(CliCommon, TheCountersNameEveryStageOfSpecSection9) {
  scheduler::Counters counters;
  const nlohmann::json j = CountersJson(counters);
  for (const char* key : {"generated", "pruned", "infeasible", "colliding", "perception_degenerate", "evaluated",
                          "pyramids", "batches", "safety_net_rejections", "rescued", "perception_cut", "tilt_limited",
                          "deadline_hit", "stage_ms", "overrun_ms"})
    EXPECT_TRUE(j.contains(key)) << key;
  for (const char* key : {"setup", "generate", "prune", "feasibility", "collision", "perception", "select",
                          "verifier_build", "verify", "total"})
    EXPECT_TRUE(j["stage_ms"].contains(key)) << key;
  scheduler::FrameResult none;
  const nlohmann::json plan = PlanJson(none, kernels::Backend::kScalar);
  EXPECT_EQ(plan["status"], "no_solution");
  EXPECT_TRUE(plan["best"].is_null());
  EXPECT_EQ(plan["backend"], "scalar");
}

TEST(CliCommon, EachStepGetsItsLabelAndARejectedFrameNoBest) {
  struct Case {
    scheduler::StepStatus status;
    bool switched, rebased;
    const char* step;
    const char* status_out;
  };
  const Case cases[] = {
      {scheduler::StepStatus::kOk, true, false, "new_plan", "ok"},
      {scheduler::StepStatus::kOk, false, false, "incumbent_kept", "ok"},
      {scheduler::StepStatus::kOk, false, true, "rebased", "ok"},
      {scheduler::StepStatus::kNoSolution, false, false, "no_solution", "no_solution"},
      {scheduler::StepStatus::kNoSolution, false, true, "rebased", "no_solution"},
      {scheduler::StepStatus::kGoalReached, false, false, "goal_reached", "goal_reached"},
      {scheduler::StepStatus::kBraking, true, false, "braking", "ok"},
      {scheduler::StepStatus::kRejected, false, false, "rejected", "rejected"},
      {scheduler::StepStatus::kHolding, false, false, "holding", "holding"},
      {scheduler::StepStatus::kHolding, true, false, "holding_stop", "holding"},
  };
  std::set<std::string> labels;
  for (const Case& k : cases) {
    scheduler::StepResult r;
    r.status = k.status;
    r.switched = k.switched;
    r.rebased = k.rebased;
    if (k.status == scheduler::StepStatus::kRejected) r.faults.reject_reason = "t: the same as the last planned frame's";
    const nlohmann::json j = StepJson(r, std::nullopt, 0.5, kernels::Backend::kSimd);
    EXPECT_EQ(j["step"], k.step) << scheduler::ToString(k.status);
    EXPECT_EQ(j["status"], k.status_out) << scheduler::ToString(k.status);
    EXPECT_EQ(j["t"], 0.5);
    EXPECT_TRUE(j["incumbent"].is_null());
    labels.insert(k.step);
    if (k.status == scheduler::StepStatus::kRejected) {
      EXPECT_EQ(j["error"], "t: the same as the last planned frame's");
      EXPECT_EQ(j["faults"]["reject_reason"], "t: the same as the last planned frame's");
      EXPECT_TRUE(j["best"].is_null());
    } else {
      EXPECT_FALSE(j.contains("error"));
      EXPECT_FALSE(j["faults"].contains("reject_reason"));
    }
  }
  EXPECT_EQ(labels.size(), 9u);  // the nine labels of the stream's contract
  scheduler::StepResult ok;
  scheduler::Incumbent inc;
  inc.choice.T = 2.0;
  inc.t_start = 1.25;
  EXPECT_EQ(StepJson(ok, inc, 1.5, kernels::Backend::kSimd)["incumbent"]["t_start"], 1.25);
}

TEST(CliCommon, ACostCandidateWritesNullForADegeneratePose) {
  scheduler::CandidateCost c;
  c.c_perc = kInf;
  c.c_speed = -1.0;
  kernels::SampleCost good, bad;
  good.t = 0.1;
  good.visible = 12;
  good.degenerate = false;
  good.pos_std = core::Vec3(0.01, 0.02, 0.03);
  bad.t = 0.2;
  bad.visible = 2;
  c.samples = {good, bad};
  const nlohmann::json j = CostJson({c});
  ASSERT_EQ(j["candidates"].size(), 1u);
  const nlohmann::json& jc = j["candidates"][0];
  EXPECT_TRUE(jc["c_perc"].is_null());
  EXPECT_EQ(jc["samples"][0]["pos_std"], nlohmann::json::parse("[0.01, 0.02, 0.03]"));
  EXPECT_EQ(jc["samples"][0]["visible"], 12);
  EXPECT_TRUE(jc["samples"][1]["pos_std"].is_null());
}

TEST(CliCommon, BackendFlagErrorsAreOneLineNamingTheFlag) {
  EXPECT_EQ(ResolveBackend("scalar"), kernels::Backend::kScalar);
  EXPECT_EQ(ResolveBackend(""), kernels::FastestBackend());
  try {
    (void)ResolveBackend("gpu");
    FAIL() << "gpu accepted";
  } catch (const UsageError& e) {
    EXPECT_EQ(std::string(e.what()), "--backend: \"gpu\" is not one of scalar, simd, cuda");
  }
  if (!kernels::CheckBackend(kernels::Backend::kCuda).ok()) {
    try {
      (void)ResolveBackend("cuda");
      FAIL() << "cuda accepted without a device";
    } catch (const UsageError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("--backend cuda: not available (", 0), 0u) << e.what();
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    }
  }
  EXPECT_THROW(ThrowIfError(core::Status::InvalidArgument("x: bad")), UsageError);
  EXPECT_NO_THROW(ThrowIfError(core::Status::Ok()));
  EXPECT_EQ(ValueOrThrow(core::Expected<int>(3)), 3);
}

}  // namespace
}  // namespace paplan::tools
