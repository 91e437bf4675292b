// The SIMD kernels one by one against float64 oracles (SPEC §2–3, §6): the batch
// sampler against SamplePoses, the three vectorisation axes of the information kernel against
// InformationMatrix, and the vectorised finish against PositionStdFromInformation.
//
// Tolerances: pose fields are float32 of float64 values, so 2e-6 relative to their scale; Λ
// entries 2e-5 relative to the largest entry (float32 sums of ≤ 500 terms).
#include "paplan/kernels/perception_simd.h"

#include <gtest/gtest.h>
#include <hwy/aligned_allocator.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <tuple>

#include "paplan/kernels/pose_covariance.h"
#include "paplan/kernels/perception_reference.h"
#include "testing/perception_scenes.h"

namespace paplan::kernels {
namespace {

struct Sampled {
  std::vector<int> lanes, first;
  hwy::AlignedFreeUniquePtr<float[]> storage;
  PoseTable table;
  std::vector<double> t;
  core::Vec3 origin;
};

Sampled Sample(const SimdKernels& k, const testing::PerceptionScene& s) {
  Sampled out;
  out.first.push_back(0);
  for (int i = 0; i < s.batch.size(); ++i) {
    out.lanes.push_back(i);
    out.first.push_back(out.first.back() + PerceptionSampleCount(s.batch.T()[i], s.perception.sample_dt));
  }
  const std::size_t stride = static_cast<std::size_t>(out.first.back()) + kFeaturePad;
  out.storage = hwy::AllocateAligned<float>(stride * kPoseFields);
  out.table = {out.storage.get(), stride};
  out.t.assign(stride, 0.0);
  out.origin = s.batch.p0(0);
  k.sample_poses(s.batch, out.lanes.data(), out.first.data(), static_cast<int>(out.lanes.size()),
                 MakeSamplingParams(s.camera, out.origin), out.table, out.t.data());
  return out;
}

TEST(SimdSampler, MatchesTheReferencePosesIncludingYawHolds) {
  const SimdKernels k = SelectSimdKernels();
  testing::PerceptionSceneSpec spec;
  spec.candidates = 40;
  spec.features = 0;
  spec.lever_arm = true;
  testing::PerceptionScene s = testing::MakePerceptionScene(21, spec);
  // Two candidates that exercise the hold rule: through the goal, and starting inside it.
  const core::Vec3 p0 = s.batch.p0(0);
  s.batch.Add(p0, core::Vec3(1, 0, 0), core::Vec3::Zero(), s.goal + core::Vec3(1.0, 0.05, 0.0), 3.0, 0.3, 40);
  s.batch.Add(s.goal + core::Vec3(0.1, 0, 0), core::Vec3::Zero(), core::Vec3::Zero(), s.goal + core::Vec3(2, 2, 0),
              2.0, 0.9, 41);
  ASSERT_GE(s.batch.hold_count()[40], 1);
  ASSERT_EQ(s.batch.hold_begin(0)[41], 0.0);
  const Sampled out = Sample(k, s);
  const core::Camera& cam = s.camera;
  const core::Mat3 R_CB = cam.R_BC.transpose();
  double worst = 0.0;
  for (int i = 0; i < s.batch.size(); ++i) {
    const auto ref = SamplePoses(s.batch.trajectory(i), s.batch.yaw_profile(i), s.perception.sample_dt);
    ASSERT_EQ(static_cast<int>(ref.size()), out.first[static_cast<std::size_t>(i) + 1] - out.first[static_cast<std::size_t>(i)]);
    for (std::size_t j = 0; j < ref.size(); ++j) {
      const PoseSample& p = ref[j];
      const std::size_t row = static_cast<std::size_t>(out.first[static_cast<std::size_t>(i)]) + j;
      EXPECT_EQ(out.t[row], p.t);  // bit-identical sample times
      const core::Mat3 R_CW = (p.R_WB * cam.R_BC).transpose();
      const core::Vec3 o = R_CW * (p.t_WB + p.R_WB * cam.t_BC - out.origin);
      const core::Vec3 w = R_CB * p.omega_B;
      const core::Vec3 kk = w.cross(R_CB * cam.t_BC) + R_CW * p.v_W;
      auto expect = [&](int field, double want, double scale) {
        const double got = out.table.field(field)[row];
        worst = std::max(worst, std::fabs(got - want) / scale);
        EXPECT_NEAR(got, want, 2e-6 * scale) << "lane " << i << " sample " << j << " field " << field;
      };
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) expect(kPoseR00 + 3 * r + c, R_CW(r, c), 1.0);
        expect(kPoseO0 + r, o[r], std::max(1.0, o.norm()));
        expect(kPoseW0 + r, w[r], std::max(1.0, w.norm()));
        expect(kPoseK0 + r, kk[r], std::max(1.0, kk.norm()));
      }
    }
  }
  std::printf("worst scaled pose-field error %.3g (%s)\n", worst, k.target);
}

TEST(SimdInformation, MatchesTheFloat64InformationMatrix) {
  const SimdKernels k = SelectSimdKernels();
  for (int nf : {0, 1, 7, 150, 500}) {
    testing::PerceptionSceneSpec spec;
    spec.candidates = 3;
    spec.features = nf;
    const testing::PerceptionScene s = testing::MakePerceptionScene(31 + static_cast<std::uint64_t>(nf), spec);
    const Sampled sampled = Sample(k, s);
    const int total = sampled.first.back();
    FeatureBuffer features;
    features.Assign(s.features, sampled.origin);
    const FeatureTable table = features.table();
    const core::Camera& c = s.camera;
    const KernelCamera kc = MakeKernelCamera(c);
    auto scratch = hwy::AllocateAligned<float>(3 * (static_cast<std::size_t>(nf) + 2 * kFeaturePad));
    const std::size_t stride = static_cast<std::size_t>(total) + kFeaturePad;
    {
      SCOPED_TRACE("features " + std::to_string(nf));
      std::vector<double> info(stride * kInfoEntries, 0.0);
      std::vector<int> visible(static_cast<std::size_t>(total), -1);
      k.information(kc, table, sampled.table, 0, total, scratch.get(), info.data(), stride, visible.data());
      int q = 0;
      for (int i = 0; i < s.batch.size(); ++i) {
        for (const PoseSample& p : SamplePoses(s.batch.trajectory(i), s.batch.yaw_profile(i), s.perception.sample_dt)) {
          core::Mat6 want;
          ASSERT_EQ(visible[static_cast<std::size_t>(q)], InformationMatrix(p, c, s.features, &want));
          want *= c.sigma_px * c.sigma_px;  // the kernels leave σ_n⁻² to the finish
          const double scale = std::max(1.0, want.cwiseAbs().maxCoeff());
          for (int a = 0; a < 6; ++a)
            for (int b = a; b < 6; ++b)
              ASSERT_NEAR(info[static_cast<std::size_t>(InfoIndex(a, b)) * stride + static_cast<std::size_t>(q)],
                          want(a, b), 2e-5 * scale)
                  << "pose " << q << " entry (" << a << ", " << b << ")";
          ++q;
        }
      }
    }
  }
}

TEST(SimdFinish, AgreesWithTheScalarFinishPoseByPose) {
  const SimdKernels k = SelectSimdKernels();
  std::mt19937_64 rng(8);
  std::normal_distribution<double> n(0.0, 1.0);
  constexpr int kPoses = 37;  // not a multiple of any lane count
  const std::size_t stride = kPoses + kFeaturePad;
  std::vector<double> info(stride * kInfoEntries, 0.0);
  std::vector<int> visible(kPoses);
  for (int q = 0; q < kPoses; ++q) {
    core::Mat6 m = core::Mat6::Zero();
    const int rows = q % 5 == 0 ? 2 : 8;  // every fifth is rank-deficient
    for (int r = 0; r < rows; ++r) {
      Eigen::Matrix<double, 2, 6> J;
      for (int i = 0; i < 12; ++i) J(i / 6, i % 6) = 50.0 * n(rng);
      m += J.transpose() * J;
    }
    for (int a = 0; a < 6; ++a)
      for (int b = a; b < 6; ++b) info[static_cast<std::size_t>(InfoIndex(a, b)) * stride + q] = m(a, b);
    visible[static_cast<std::size_t>(q)] = q % 7 == 3 ? 4 : 20;  // some below min_visible
  }
  std::vector<double> sd(3 * kPoses, -1.0);
  std::vector<unsigned char> ok(kPoses, 2);
  k.finish(info.data(), stride, visible.data(), kPoses, 1.0 / 9.0, 6, sd.data(), ok.data());
  for (int q = 0; q < kPoses; ++q) {
    double packed[kInfoEntries], want[3];
    for (int e = 0; e < kInfoEntries; ++e) packed[e] = info[static_cast<std::size_t>(e) * stride + q];
    const bool good = visible[static_cast<std::size_t>(q)] >= 6 && PositionStdFromInformation(packed, 1.0 / 9.0, want);
    ASSERT_EQ(ok[static_cast<std::size_t>(q)], good ? 1 : 0) << "pose " << q;
    if (!good) continue;
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(sd[3 * static_cast<std::size_t>(q) + i], want[i], 1e-12 * want[i]);
  }
}

// The same candidates, yawing by `mode` (core/yaw_policy.h), plus three that exercise every
// hold of both modes: through the goal, from a hover inside the goal radius, and a reversal whose
// horizontal speed drops below the velocity rule's threshold half way.
core::CandidateBatch WithYawMode(const testing::PerceptionScene& s, core::YawMode mode) {
  core::YawPolicy policy = s.batch.yaw_policy();
  policy.mode = mode;
  core::CandidateBatch b(policy);
  for (int i = 0; i < s.batch.size(); ++i)
    b.Add(s.batch.p0(i), s.batch.v0(i), s.batch.a0(i), s.batch.end_point(i),
          s.batch.T()[i], s.batch.yaw0()[i], s.batch.id()[i]);
  const core::Vec3 p0 = s.goal - core::Vec3(2.0, 0.0, 0.0);
  const int n = s.batch.size();
  b.Add(p0, core::Vec3(1, 0, 0), core::Vec3::Zero(), s.goal + core::Vec3(1.0, 0.05, 0.0), 3.0, 0.3, n);
  b.Add(s.goal + core::Vec3(0.1, 0, 0), core::Vec3::Zero(), core::Vec3::Zero(), s.goal + core::Vec3(2, 2, 0), 2.0, 0.9,
        n + 1);
  b.Add(p0, core::Vec3(2, 0.3, 0), core::Vec3::Zero(), p0 + core::Vec3(-1.0, 0.5, 0.2), 3.0, -0.4, n + 2);
  return b;
}

using YawModeParam = std::tuple<core::YawMode, int>;  // mode, scene candidates

class SimdSamplerYawModes : public ::testing::TestWithParam<YawModeParam> {};

TEST_P(SimdSamplerYawModes, MatchesTheReferencePosesOfTheLanesYawMode) {
  const auto [mode, n] = GetParam();
  const SimdKernels k = SelectSimdKernels();
  testing::PerceptionSceneSpec spec;
  spec.candidates = n;
  spec.features = 0;
  spec.lever_arm = true;
  testing::PerceptionScene s = testing::MakePerceptionScene(61 + static_cast<std::uint64_t>(n), spec);
  s.batch = WithYawMode(s, mode);
  int with_holds = 0;
  for (int i = 0; i < s.batch.size(); ++i) {
    ASSERT_EQ(s.batch.yaw_mode()[i], mode);
    with_holds += s.batch.hold_count()[i] > 0;
  }
  EXPECT_GE(with_holds, 2);
  const Sampled out = Sample(k, s);
  const core::Camera& cam = s.camera;
  const core::Mat3 R_CB = cam.R_BC.transpose();
  double worst = 0.0;
  for (int i = 0; i < s.batch.size(); ++i) {
    const auto ref = SamplePoses(s.batch.trajectory(i), s.batch.yaw_profile(i), s.perception.sample_dt);
    const std::size_t first = static_cast<std::size_t>(out.first[static_cast<std::size_t>(i)]);
    ASSERT_EQ(static_cast<int>(ref.size()), out.first[static_cast<std::size_t>(i) + 1] - static_cast<int>(first));
    for (std::size_t j = 0; j < ref.size(); ++j) {
      const PoseSample& p = ref[j];
      const std::size_t row = first + j;
      EXPECT_EQ(out.t[row], p.t);
      const core::Mat3 R_CW = (p.R_WB * cam.R_BC).transpose();
      const core::Vec3 o = R_CW * (p.t_WB + p.R_WB * cam.t_BC - out.origin);
      const core::Vec3 w = R_CB * p.omega_B;
      const core::Vec3 kk = w.cross(R_CB * cam.t_BC) + R_CW * p.v_W;
      auto expect = [&](int field, double want, double scale) {
        const double got = out.table.field(field)[row];
        worst = std::max(worst, std::fabs(got - want) / scale);
        EXPECT_NEAR(got, want, 2e-6 * scale) << "lane " << i << " sample " << j << " field " << field;
      };
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) expect(kPoseR00 + 3 * r + c, R_CW(r, c), 1.0);
        expect(kPoseO0 + r, o[r], std::max(1.0, o.norm()));
        expect(kPoseW0 + r, w[r], std::max(1.0, w.norm()));
        expect(kPoseK0 + r, kk[r], std::max(1.0, kk.norm()));
      }
    }
  }
  std::printf("[ %s ] %d lanes: worst scaled pose-field error %.3g (%s)\n", core::ToString(mode), s.batch.size(), worst,
              k.target);
}

constexpr int W = core::CandidateBatch::kLaneMultiple;

INSTANTIATE_TEST_SUITE_P(Modes, SimdSamplerYawModes,
                         ::testing::Combine(::testing::Values(core::YawMode::kFaceGoal, core::YawMode::kFaceVelocity),
                                            ::testing::Values(0, 1, W - 1, W, W + 1, 8 * W + 2)),
                         [](const ::testing::TestParamInfo<YawModeParam>& info) {
                           return std::string(core::ToString(std::get<0>(info.param))) + "_scene" +
                                  std::to_string(std::get<1>(info.param));
                         });

}  // namespace
}  // namespace paplan::kernels
