#include "paplan/scheduler/planner_session.h"

#include <gtest/gtest.h>

#include <vector>

#include "paplan/core/seed.h"

#include "testing/depth_scenes.h"
#include "testing/planner_scenes.h"

namespace paplan::scheduler {
namespace {

// The room scene of the planner tests, seen by a 160×120 depth camera facing a wall 8 m ahead.
struct WallFrame {
  FrameInput in;
  core::DepthImage depth;
};

WallFrame MakeWallFrame(std::uint64_t seed) {
  WallFrame f{testing::RoomScene(seed), {}};
  f.in.camera = testing::RappidsPlanningCamera();
  f.depth = testing::SceneFromFunction(f.in.camera, [](int, int) { return 8.0f; });
  f.in.config.candidates = 256;
  return f;
}

void ExpectSameChoice(const FrameResult& a, const FrameResult& b) {
  ASSERT_EQ(a.best.has_value(), b.best.has_value());
  if (a.best) {
    EXPECT_EQ(a.best->id, b.best->id);
    EXPECT_EQ(a.best->c_tot, b.best->c_tot);
    EXPECT_EQ(a.best->pf, b.best->pf);
  }
  for (int s = 0; s < kStageCount; ++s) EXPECT_EQ(a.counters.by_stage[s], b.counters.by_stage[s]) << s;
  EXPECT_EQ(a.counters.pyramids, b.counters.pyramids);
}

TEST(PlannerSession, PlanIsTheFrameSearchWithTheFramesOwnCollisionStage) {
  const WallFrame f = MakeWallFrame(3);
  auto stage = FrameCollisionStage::Create(f.depth, f.in.camera, f.in.state, f.in.config).value();
  const FrameResult direct = PlanFrame(f.in, *stage).value();
  PlannerSession session(f.in.config);
  const FrameResult via_session = session.Plan(f.in, f.depth).value();
  ASSERT_TRUE(via_session.best.has_value());
  ExpectSameChoice(direct, via_session);
  EXPECT_GT(via_session.counters.stage_ms.setup_ms, 0.0);
  EXPECT_FALSE(session.incumbent().has_value());  // Plan leaves the receding-horizon state alone
  ASSERT_NE(session.last_collision(), nullptr);
}

TEST(PlannerSession, ThePublishModeFollowsTheConfiguration) {
  WallFrame f = MakeWallFrame(4);
  PlannerSession deterministic(f.in.config);
  ASSERT_TRUE(deterministic.Plan(f.in, f.depth).ok());
  EXPECT_TRUE(deterministic.last_collision()->DeterministicInParallel());

  f.in.config.candidates = 0;
  f.in.config.budget_ms = 20.0;
  PlannerSession budget(f.in.config);
  ASSERT_TRUE(budget.Plan(f.in, f.depth).ok());
  EXPECT_FALSE(budget.last_collision()->DeterministicInParallel());
  EXPECT_EQ(budget.margin_ms(), kDefaultMarginMs);  // the cold first frame is not measured
  ASSERT_TRUE(budget.Plan(f.in, f.depth).ok());
  EXPECT_NE(budget.margin_ms(), kDefaultMarginMs);  // the second is
}

TEST(PlannerSession, StepsKeepTheIncumbentAcrossFramesLikeTheRecedingHorizonPlanner) {
  WallFrame f = MakeWallFrame(5);
  f.in.config.seed = 40;
  PlannerSession session(f.in.config);
  RecedingHorizonPlanner reference;
  double t = 0.0;
  FrameData frame = f.in;
  for (int k = 0; k < 5; ++k) {
    FrameInput in = f.in;
    static_cast<FrameData&>(in) = frame;
    in.config.seed = FrameSeed(40, static_cast<std::uint64_t>(k));  // the session's rule for frame k
    auto stage = FrameCollisionStage::Create(f.depth, in.camera, in.state, in.config).value();
    const StepResult want = reference.Step(in, t, *stage).value();
    const StepResult got = session.Step(frame, f.depth, t).value();
    EXPECT_EQ(got.status, want.status);
    EXPECT_EQ(got.switched, want.switched);
    ExpectSameChoice(got.frame, want.frame);
    ASSERT_TRUE(session.incumbent().has_value());
    EXPECT_EQ(session.incumbent()->choice.id, reference.incumbent()->choice.id);
    t += 1.0 / 15.0;
    testing::FollowTo(session.incumbent()->trajectory(), session.incumbent()->t_start, t, &frame);
  }
}

// Frame k of a session draws with FrameSeed(seed, k), k counted from construction or Reset(): a
// replay of the same frames gives the same choices, and a frame that fails uses no index.
TEST(PlannerSession, FrameKPlansWithTheSeedOfFrameK) {
  EXPECT_EQ(FrameSeed(7, 0), core::DeriveSeed(7, 0));
  EXPECT_NE(FrameSeed(7, 0), FrameSeed(7, 1));
  WallFrame f = MakeWallFrame(9);
  f.in.config.seed = 11;
  auto run = [&](PlannerSession& session, bool with_bad_frame) {
    std::vector<FrameResult> out;
    FrameData frame = f.in;
    core::Camera other = frame.camera;
    other.width = 80;
    other.cx = 40;
    FrameData bad = frame;
    bad.camera = other;
    double t = 0.0;
    for (int k = 0; k < 3; ++k) {
      if (with_bad_frame && k == 1) {
        EXPECT_FALSE(session.Step(bad, f.depth, t).ok());
      }
      out.push_back(session.Step(frame, f.depth, t).value().frame);
      t += 1.0 / 15.0;
      if (session.incumbent()) testing::FollowTo(session.incumbent()->trajectory(), session.incumbent()->t_start, t, &frame);
    }
    return out;
  };
  PlannerSession a(f.in.config), b(f.in.config);
  const auto first = run(a, false);
  const auto replay = run(b, true);
  a.Reset();
  const auto after_reset = run(a, false);
  ASSERT_EQ(first.size(), 3u);
  for (std::size_t k = 0; k < first.size(); ++k) {
    SCOPED_TRACE("frame " + std::to_string(k));
    {
      SCOPED_TRACE("a bad frame between");
      ExpectSameChoice(first[k], replay[k]);
    }
    SCOPED_TRACE("after Reset");
    ExpectSameChoice(first[k], after_reset[k]);
  }
  // Frame 0's choice is the one-frame search's with the seed FrameSeed(11, 0); Plan draws with
  // the configured seed itself.
  PlannerSession c(f.in.config);
  core::PlannerConfig seeded = f.in.config;
  seeded.seed = FrameSeed(11, 0);
  c.Reconfigure(seeded);
  const FrameResult zero = c.Plan(f.in, f.depth).value();
  ASSERT_TRUE(zero.best.has_value() && first[0].best.has_value());
  EXPECT_EQ(zero.best->id, first[0].best->id);
  EXPECT_EQ(zero.best->c_tot, first[0].best->c_tot);
  PlannerSession d(f.in.config);
  const FrameResult unseeded = d.Plan(f.in, f.depth).value();
  ASSERT_TRUE(unseeded.best.has_value());
  EXPECT_NE(unseeded.best->pf, zero.best->pf);
}

TEST(PlannerSession, ADepthImageOfTheWrongSizeIsAnErrorNotAPlan) {
  const WallFrame f = MakeWallFrame(6);
  core::Camera other = f.in.camera;
  other.width = 80;
  other.cx = 40;
  FrameData frame = f.in;
  frame.camera = other;
  PlannerSession session(f.in.config);
  const auto r = session.Plan(frame, f.depth);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("width"), std::string::npos) << r.status().message();
  EXPECT_FALSE(session.Step(frame, f.depth, 0.0).ok());
}

TEST(PlannerSession, ReportsTheGoalWithoutPlanning) {
  WallFrame f = MakeWallFrame(7);
  f.in.goal = f.in.state.p + core::Vec3(0.1, 0.0, 0.0);
  PlannerSession session(f.in.config);
  const StepResult r = session.Step(f.in, f.depth, 0.0).value();
  EXPECT_EQ(r.status, StepStatus::kGoalReached);
  EXPECT_EQ(r.frame.counters.generated(), 0);
}

}  // namespace
}  // namespace paplan::scheduler
