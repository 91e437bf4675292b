// Backend equivalence of the perception engine against the float64 reference (SPEC §6).
//
// Tolerance: c_perc of the float32 backends within 1e-4 relative of the reference (SPEC §6);
// visible counts and degenerate flags identical. Scenes avoid features within a small margin of
// a visibility boundary (testing/perception_scenes.h), where float32 and float64 may legitimately
// disagree. The worst relative error is printed and recorded as a test property.
#include "paplan/kernels/perception_engine.h"

#include <gtest/gtest.h>
#include <hwy/targets.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <tuple>
#include <vector>

#include "testing/perception_scenes.h"
#include "testing/sanitized.h"

namespace paplan::kernels {
namespace {

using core::Stage;
constexpr int W = core::CandidateBatch::kLaneMultiple;
constexpr double kTolerance = 1e-4;

struct Oracle {
  std::vector<PerceptionCost> costs;  // per lane
};

Oracle Reference(const testing::PerceptionScene& s) {
  Oracle o;
  for (int i = 0; i < s.batch.size(); ++i) {
    const auto poses = SamplePoses(s.batch.trajectory(i), s.batch.yaw_profile(i), s.perception.sample_dt);
    o.costs.push_back(PerceptionCostReference(poses, s.camera, s.features, s.perception.min_visible_features));
  }
  return o;
}

struct Errors {
  double c_perc = 0.0;   // worst relative error of c_perc
  double pos_std = 0.0;  // worst relative error of one sample's pos_std component
  int compared = 0;      // non-degenerate candidates compared
};

// Evaluates the scene with the engine and compares everything with the oracle.
void ExpectMatches(PerceptionEngine& engine, const testing::PerceptionScene& s, std::uint64_t seed, Errors* err) {
  SCOPED_TRACE("seed " + std::to_string(seed) + ", exposure " + std::to_string(s.camera.exposure_s) +
               " s, lever arm " + std::to_string(s.camera.t_BC.norm()) + " m, dropped features " +
               std::to_string(s.dropped));
  const Oracle ref = Reference(s);
  core::CandidateBatch batch = s.batch;
  ASSERT_TRUE(engine.SetScene(s.camera, s.perception, s.features).ok());
  PerceptionDetail detail;
  ASSERT_TRUE(engine.EvaluatePending(&batch, &detail).ok());
  ASSERT_EQ(detail.first.size(), static_cast<std::size_t>(batch.size()) + 1);
  for (int i = 0; i < batch.size(); ++i) {
    SCOPED_TRACE("lane " + std::to_string(i));
    const PerceptionCost& r = ref.costs[static_cast<std::size_t>(i)];
    EXPECT_EQ(batch.stage()[i] == Stage::kPerceptionDegenerate, r.degenerate);
    if (!r.degenerate) {
      EXPECT_EQ(batch.stage()[i], Stage::kPending);
    }
    const int a = detail.first[static_cast<std::size_t>(i)], b = detail.first[static_cast<std::size_t>(i) + 1];
    ASSERT_EQ(b - a, static_cast<int>(r.samples.size()));
    for (int j = 0; j < b - a; ++j) {
      const SampleCost& got = detail.samples[static_cast<std::size_t>(a + j)];
      const SampleCost& want = r.samples[static_cast<std::size_t>(j)];
      EXPECT_EQ(got.t, want.t) << "sample " << j;
      ASSERT_EQ(got.visible, want.visible) << "sample " << j;
      ASSERT_EQ(got.degenerate, want.degenerate) << "sample " << j;
      if (!want.degenerate)
        for (int c = 0; c < 3; ++c)
          err->pos_std = std::max(err->pos_std, std::fabs(got.pos_std[c] - want.pos_std[c]) / want.pos_std[c]);
    }
    if (r.degenerate) {
      EXPECT_TRUE(std::isinf(batch.c_perc()[i]));
    } else {
      const double rel = std::fabs(batch.c_perc()[i] - r.c_perc) / r.c_perc;
      err->c_perc = std::max(err->c_perc, rel);
      ++err->compared;
      EXPECT_LE(rel, kTolerance) << "c_perc " << batch.c_perc()[i] << " vs reference " << r.c_perc;
      if (engine.backend() == Backend::kScalar) {
        EXPECT_EQ(batch.c_perc()[i], r.c_perc);
      }
    }
  }
}

using Param = std::tuple<Backend, int, int>;  // backend, batch size, feature count

class PerceptionEngineEquivalence : public ::testing::TestWithParam<Param> {};

TEST_P(PerceptionEngineEquivalence, MatchesTheFloat64ReferenceAtThreeExposures) {
  const auto [backend, n, nf] = GetParam();
  auto engine = MakePerceptionEngine(backend);
  if (!engine.ok()) GTEST_SKIP() << "backend unavailable: " << engine.status().message();
  Errors err;
  // Indoor, cloudy with a lever arm and a tilted mount, sunny (SPEC §10 exposures).
  const std::tuple<double, bool> lights[] = {{0.008, false}, {0.0005, true}, {0.00005, false}};
  for (int li = 0; li < 3; ++li) {
    testing::PerceptionSceneSpec spec;
    spec.candidates = n;
    spec.features = nf;
    spec.exposure_s = std::get<0>(lights[li]);
    spec.lever_arm = std::get<1>(lights[li]);
    const std::uint64_t seed = 7919u * static_cast<std::uint64_t>(n) + 31u * static_cast<std::uint64_t>(nf) + li;
    ExpectMatches(**engine, testing::MakePerceptionScene(seed, spec), seed, &err);
  }
  std::printf("[ %s ] batch %d, features %d: worst relative error c_perc %.3g, pos_std %.3g (%d candidates)\n",
              ToString(backend), n, nf, err.c_perc, err.pos_std, err.compared);
  RecordProperty("worst_c_perc_rel_error", std::to_string(err.c_perc));
  RecordProperty("worst_pos_std_rel_error", std::to_string(err.pos_std));
}

std::string ParamName(const ::testing::TestParamInfo<Param>& info) {
  return std::string(ToString(std::get<0>(info.param))) + "_batch" + std::to_string(std::get<1>(info.param)) +
         "_features" + std::to_string(std::get<2>(info.param));
}

// The largest feature count is 2000, and 250 under the sanitizers (testing/sanitized.h), where
// the scalar case took 10 minutes at 2000 features and batch 8W+2 (the float64 reference twice)
// and 2 at 400.
INSTANTIATE_TEST_SUITE_P(Backends, PerceptionEngineEquivalence,
                         ::testing::Combine(::testing::Values(Backend::kScalar, Backend::kSimd, Backend::kCuda),
                                            ::testing::Values(0, 1, W - 1, W, W + 1, 8 * W + 2),
                                            ::testing::Values(0, 1, 5, 150,
                                                              testing::CasesUnlessSanitized(2000, 250))),
                         ParamName);

// Every yaw mode (core/yaw_policy.h) through every backend: the scene's candidates again, with
// the batch's policy switched to `mode` (under kFaceVelocity every candidate ends held, at rest;
// under kAware each turns to its own end yaw).
class PerceptionEngineYawModes : public ::testing::TestWithParam<std::tuple<Backend, core::YawMode>> {};

TEST_P(PerceptionEngineYawModes, MatchesTheFloat64ReferenceForEveryYawMode) {
  const auto [backend, mode] = GetParam();
  auto engine = MakePerceptionEngine(backend);
  if (!engine.ok()) GTEST_SKIP() << "backend unavailable: " << engine.status().message();
  testing::PerceptionSceneSpec spec;
  spec.candidates = 2 * W + 3;
  spec.features = 150;
  spec.lever_arm = true;
  testing::PerceptionScene s = testing::MakePerceptionScene(71, spec);
  core::YawPolicy policy = s.batch.yaw_policy();
  policy.mode = mode;
  core::CandidateBatch b(policy);
  // Under kAware each candidate turns by its own angle, up to ±3.6 rad (wrapped to the short way).
  for (int i = 0; i < s.batch.size(); ++i)
    b.Add(s.batch.p0(i), s.batch.v0(i), s.batch.a0(i), s.batch.end_point(i),
          s.batch.T()[i], s.batch.yaw0()[i], s.batch.id()[i], s.batch.yaw0()[i] + 1.2 * (i % 7 - 3));
  s.batch = b;
  Errors err;
  ExpectMatches(**engine, s, 71, &err);
  EXPECT_GT(err.compared, 0);
  std::printf("[ %s, yaw %s ] worst relative error c_perc %.3g, pos_std %.3g (%d candidates)\n", ToString(backend),
              core::ToString(mode), err.c_perc, err.pos_std, err.compared);
}

INSTANTIATE_TEST_SUITE_P(Backends, PerceptionEngineYawModes,
                         ::testing::Combine(::testing::Values(Backend::kScalar, Backend::kSimd, Backend::kCuda),
                                            ::testing::Values(core::YawMode::kFaceGoal, core::YawMode::kFaceVelocity,
                                                              core::YawMode::kAware)),
                         [](const ::testing::TestParamInfo<std::tuple<Backend, core::YawMode>>& info) {
                           return std::string(ToString(std::get<0>(info.param))) + "_" +
                                  core::ToString(std::get<1>(info.param));
                         });

// The binary must run on CPUs without the best target: force each of Highway's lower ones.
class SimdTargetEquivalence : public ::testing::TestWithParam<std::int64_t> {
 protected:
  void TearDown() override { hwy::SetSupportedTargetsForTest(0); }
};

TEST_P(SimdTargetEquivalence, LowerTargetsMatchTheReferenceToo) {
  const std::int64_t target = GetParam();
  if ((hwy::SupportedTargets() & target) == 0) GTEST_SKIP() << hwy::TargetName(target) << " not supported by this CPU";
  hwy::SetSupportedTargetsForTest(target);
  auto engine = MakePerceptionEngine(Backend::kSimd);
  ASSERT_TRUE(engine.ok());
  EXPECT_NE((*engine)->description().find(hwy::TargetName(target)), std::string::npos) << (*engine)->description();
  testing::PerceptionSceneSpec spec;
  spec.candidates = W + 1;
  spec.features = 150;
  spec.lever_arm = true;
  Errors err;
  ExpectMatches(**engine, testing::MakePerceptionScene(99, spec), 99, &err);
  EXPECT_GT(err.compared, 0);
  std::printf("[ %s ] worst relative error c_perc %.3g\n", hwy::TargetName(target), err.c_perc);
}

// Every target the kernels were compiled for (HWY_TARGETS), the best first: on x86-64 AVX3
// down to SSSE3 and the portable fallback (HWY_SCALAR in gcc builds, HWY_EMU128 in clang's); on
// 64-bit Arm NEON alone (kernels/CMakeLists.txt leaves SVE out; Highway builds no fallback there).
std::vector<std::int64_t> CompiledTargets() {
  std::vector<std::int64_t> targets;
  for (std::int64_t bits = HWY_TARGETS; bits != 0; bits &= bits - 1) targets.push_back(bits & -bits);
  return targets;
}

INSTANTIATE_TEST_SUITE_P(Targets, SimdTargetEquivalence, ::testing::ValuesIn(CompiledTargets()),
                         [](const ::testing::TestParamInfo<std::int64_t>& info) {
                           return std::string(hwy::TargetName(info.param));
                         });

TEST(PerceptionBackend, ParsesAndPrintsEveryName) {
  for (Backend b : {Backend::kScalar, Backend::kSimd, Backend::kCuda}) {
    auto parsed = ParseBackend(ToString(b));
    ASSERT_TRUE(parsed.ok());
    EXPECT_EQ(*parsed, b);
  }
  auto bad = ParseBackend("avx9");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("avx9"), std::string::npos);
}

TEST(PerceptionBackend, MissingCudaIsAStatusNotAThrow) {
  const core::Status s = CheckBackend(Backend::kCuda);
  auto engine = MakePerceptionEngine(Backend::kCuda);
  EXPECT_EQ(engine.ok(), s.ok());
  if (!s.ok()) {
    EXPECT_EQ(s.code(), core::StatusCode::kUnavailable);
    EXPECT_EQ(s.message().rfind("cuda: ", 0), 0u) << s.message();
    EXPECT_EQ(engine.status().message(), s.message());
    EXPECT_EQ(FastestBackend(), Backend::kSimd);
  } else {
    EXPECT_EQ(FastestBackend(), Backend::kCuda);
  }
  EXPECT_TRUE(CheckBackend(Backend::kScalar).ok());
  EXPECT_TRUE(CheckBackend(Backend::kSimd).ok());
}

class PerceptionEngineContract : public ::testing::TestWithParam<Backend> {};

TEST_P(PerceptionEngineContract, RefusesToEvaluateBeforeASceneIsSet) {
  auto engine = MakePerceptionEngine(GetParam());
  if (!engine.ok()) GTEST_SKIP() << engine.status().message();
  core::CandidateBatch batch;
  batch.Add(core::Vec3::Zero(), core::Vec3::Zero(), core::Vec3::Zero(), core::Vec3(2, 0, 0), 1.0, 0.0, 0);
  EXPECT_FALSE((*engine)->EvaluatePending(&batch).ok());
  core::Camera bad;
  bad.fx = -1.0;
  const core::Status s = (*engine)->SetScene(bad, {}, {});
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("camera.fx"), std::string::npos) << s.message();
}

TEST_P(PerceptionEngineContract, LeavesRejectedLanesAndPaddingUntouched) {
  auto engine = MakePerceptionEngine(GetParam());
  if (!engine.ok()) GTEST_SKIP() << engine.status().message();
  testing::PerceptionSceneSpec spec;
  spec.candidates = 5;
  testing::PerceptionScene s = testing::MakePerceptionScene(5, spec);
  core::CandidateBatch batch = s.batch;
  batch.stage()[1] = Stage::kCollision;
  batch.stage()[3] = Stage::kPruned;
  ASSERT_TRUE((*engine)->SetScene(s.camera, s.perception, s.features).ok());
  PerceptionDetail detail;
  ASSERT_TRUE((*engine)->EvaluatePending(&batch, &detail).ok());
  EXPECT_EQ(batch.stage()[1], Stage::kCollision);
  EXPECT_EQ(batch.stage()[3], Stage::kPruned);
  EXPECT_TRUE(std::isinf(batch.c_perc()[1]));
  EXPECT_TRUE(std::isinf(batch.c_perc()[3]));
  EXPECT_EQ(detail.first[1], detail.first[2]);
  EXPECT_EQ(detail.first[3], detail.first[4]);
  for (int lane : {0, 2, 4}) EXPECT_GT(detail.first[lane + 1], detail.first[lane]);
  for (int lane = batch.size(); lane < batch.padded_size(); ++lane) {
    EXPECT_EQ(batch.stage()[lane], Stage::kPadding);
    EXPECT_TRUE(std::isinf(batch.c_perc()[lane]));
  }
  // An explicit lane subset gives the same costs as the full pass.
  core::CandidateBatch again = s.batch;
  const int lanes[] = {2, 4};
  ASSERT_TRUE((*engine)->Evaluate(&again, lanes, 2).ok());
  EXPECT_EQ(again.c_perc()[2], batch.c_perc()[2]);
  EXPECT_EQ(again.c_perc()[4], batch.c_perc()[4]);
  EXPECT_TRUE(std::isinf(again.c_perc()[0]));
}

// The cut (CostCut): a lane is cut only when its full cost would exceed c_max too, its c_perc
// is then a lower bound of the full one, and every lane that is not cut has the bit-identical
// c_perc and stage of the evaluation without a cut. The backends that do not cut (the scalar
// oracle; CUDA) evaluate every lane to the end.
TEST_P(PerceptionEngineContract, TheCutStopsOnlyLanesThatCannotBeatTheBoundAndChangesNoOther) {
  auto engine = MakePerceptionEngine(GetParam());
  if (!engine.ok()) GTEST_SKIP() << engine.status().message();
  constexpr double kPerc = 100.0;
  int cut_total = 0, lanes_total = 0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    testing::PerceptionSceneSpec spec;
    spec.candidates = 3 * W;
    const testing::PerceptionScene s = testing::MakePerceptionScene(seed, spec);
    ASSERT_TRUE((*engine)->SetScene(s.camera, s.perception, s.features).ok());
    core::CandidateBatch full = s.batch;
    ASSERT_TRUE((*engine)->EvaluatePending(&full).ok());
    // c_max: the median c_tot of the non-degenerate lanes, so that about half could be cut.
    std::vector<double> c_tot;
    for (int i = 0; i < full.size(); ++i)
      if (full.stage()[i] == Stage::kPending) c_tot.push_back(TotalCost(kPerc, full.c_perc()[i], full.c_speed()[i]));
    ASSERT_FALSE(c_tot.empty());
    std::nth_element(c_tot.begin(), c_tot.begin() + c_tot.size() / 2, c_tot.end());
    const CostCut cut{kPerc, c_tot[c_tot.size() / 2]};
    core::CandidateBatch with_cut = s.batch;
    std::vector<int> lanes;
    for (int i = 0; i < with_cut.size(); ++i)
      if (with_cut.stage()[i] == Stage::kPending) lanes.push_back(i);
    ASSERT_TRUE((*engine)->Evaluate(&with_cut, lanes.data(), static_cast<int>(lanes.size()), nullptr, &cut).ok());
    for (int i : lanes) {
      SCOPED_TRACE("lane " + std::to_string(i));
      ++lanes_total;
      if (with_cut.stage()[i] == Stage::kPerceptionCut) {
        ++cut_total;
        EXPECT_GT(TotalCost(kPerc, with_cut.c_perc()[i], with_cut.c_speed()[i]), cut.c_max);
        // A lane whose later sample is degenerate may be cut before it: it cannot win either.
        if (full.stage()[i] == Stage::kPerceptionDegenerate) continue;
        ASSERT_EQ(full.stage()[i], Stage::kPending);
        EXPECT_GT(TotalCost(kPerc, full.c_perc()[i], full.c_speed()[i]), cut.c_max);
        EXPECT_LE(with_cut.c_perc()[i], full.c_perc()[i]);
      } else {
        EXPECT_EQ(with_cut.stage()[i], full.stage()[i]);
        EXPECT_TRUE(with_cut.c_perc()[i] == full.c_perc()[i] ||
                    (std::isinf(with_cut.c_perc()[i]) && std::isinf(full.c_perc()[i])))
            << with_cut.c_perc()[i] << " vs " << full.c_perc()[i];
      }
    }
    // With the per-sample detail nothing is cut: the detail lists every sample.
    core::CandidateBatch detailed = s.batch;
    PerceptionDetail detail;
    ASSERT_TRUE((*engine)->Evaluate(&detailed, lanes.data(), static_cast<int>(lanes.size()), &detail, &cut).ok());
    for (int i : lanes) EXPECT_NE(detailed.stage()[i], Stage::kPerceptionCut);
  }
  std::printf("[ %s ] cut %d of %d lanes at the median c_tot\n", ToString(GetParam()), cut_total, lanes_total);
  if (GetParam() == Backend::kSimd) {
    EXPECT_GT(cut_total, lanes_total / 8);
  } else {
    EXPECT_EQ(cut_total, 0);
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, PerceptionEngineContract,
                         ::testing::Values(Backend::kScalar, Backend::kSimd, Backend::kCuda),
                         [](const ::testing::TestParamInfo<Backend>& info) { return std::string(ToString(info.param)); });

}  // namespace
}  // namespace paplan::kernels
