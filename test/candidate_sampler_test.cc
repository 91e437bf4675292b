#include "paplan/core/candidate_sampler.h"

#include <gtest/gtest.h>

#include <cmath>

#include "testing/planner_scenes.h"

namespace paplan::core {
namespace {

using testing::YawedState;

TEST(CandidateSampler, TheSameSeedReproducesTheBatchExactly) {
  const Camera cam;
  CandidateSampler a(cam, YawedState(), SamplingRange{}, 99), b(cam, YawedState(), SamplingRange{}, 99),
      c(cam, YawedState(), SamplingRange{}, 100);
  bool any_differs = false;
  for (int i = 0; i < 1000; ++i) {
    const CandidateSample x = a.Next(), y = b.Next(), z = c.Next();
    EXPECT_EQ(x.pf_W, y.pf_W);
    EXPECT_EQ(x.T, y.T);
    any_differs = any_differs || x.pf_W != z.pf_W;
  }
  EXPECT_TRUE(any_differs);
}

TEST(CandidateSampler, EndPointsProjectInsideTheImageAtTheSampledDepth) {
  Camera cam;
  cam.t_BC = Vec3(0.1, 0.0, -0.05);
  const VehicleState st = YawedState();
  SamplingRange range;
  CandidateSampler s(cam, st, range, 5);
  const Mat3 R_WC = st.R_WB * cam.R_BC;
  const Vec3 t_WC = st.p + st.R_WB * cam.t_BC;
  for (int i = 0; i < 2000; ++i) {
    const CandidateSample c = s.Next();
    const Vec3 pc = R_WC.transpose() * (c.pf_W - t_WC);  // independent path back to the camera frame
    EXPECT_LT((pc - c.pf_C).norm(), 1e-12);
    EXPECT_GE(pc.z(), range.depth_min);
    EXPECT_LT(pc.z(), range.depth_max);
    const Vec2 uv = cam.Project(pc);
    EXPECT_GE(uv.x(), range.edge_margin_px - 1e-9);
    EXPECT_LT(uv.x(), cam.width - range.edge_margin_px + 1e-9);
    EXPECT_GE(uv.y(), range.edge_margin_px - 1e-9);
    EXPECT_LT(uv.y(), cam.height - range.edge_margin_px + 1e-9);
    EXPECT_GE(c.T, range.T_min);
    EXPECT_LT(c.T, range.T_max);
    const Trajectory tr = s.Build(c);
    EXPECT_LT((tr.Position(0) - st.p).norm(), 1e-12);
    EXPECT_LT((tr.Position(c.T) - c.pf_W).norm(), 1e-9);
  }
}

// Body pitched nose-down by 30° (as when it accelerates forward): the elevation of the end
// points seen from the vehicle, in degrees, averaged over n draws.
double MeanElevationDeg(SamplingAttitude attitude, int n) {
  const Camera cam;
  VehicleState st;
  st.p = Vec3(0.0, 0.0, 1.5);
  st.R_WB = (Eigen::AngleAxisd(0.4, Vec3::UnitZ()) * Eigen::AngleAxisd(0.5236, Vec3::UnitY())).toRotationMatrix();
  SamplingRange range;
  range.attitude = attitude;
  CandidateSampler s(cam, st, range, 17);
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    const Vec3 d = s.Next().pf_W - st.p;
    sum += std::atan2(d.z(), d.head<2>().norm()) * 180.0 / M_PI;
  }
  return sum / n;
}

TEST(CandidateSampler, LevelSamplingDoesNotTiltTheEndPointsWithThePitchedBody) {
  // Pitched down 30°, the body's camera looks down: its end points lie about 30° low. With
  // the roll and pitch removed they straddle the horizon (the image is symmetric about cy).
  EXPECT_LT(MeanElevationDeg(SamplingAttitude::kBody, 4000), -25.0);
  EXPECT_NEAR(MeanElevationDeg(SamplingAttitude::kLevel, 4000), 0.0, 1.5);
}

TEST(CandidateSampler, LevelSamplingKeepsTheHeadingAndIsSpecSamplingWhenLevel) {
  const Camera cam;
  const VehicleState st = YawedState();  // yaw 0.6, level: both attitudes agree bit for bit
  SamplingRange level;
  level.attitude = SamplingAttitude::kLevel;
  CandidateSampler a(cam, st, SamplingRange{}, 7), b(cam, st, level, 7);
  for (int i = 0; i < 200; ++i) EXPECT_EQ(a.Next().pf_W, b.Next().pf_W);
  // Rolled and pitched, the level rotation keeps the heading of the body's x-axis.
  const Mat3 R = (Eigen::AngleAxisd(-2.0, Vec3::UnitZ()) * Eigen::AngleAxisd(0.3, Vec3::UnitY()) *
                  Eigen::AngleAxisd(-0.2, Vec3::UnitX())).toRotationMatrix();
  const Mat3 L = LevelRotation(R);
  EXPECT_LT((L * Vec3::UnitZ() - Vec3::UnitZ()).norm(), 1e-12);
  const Vec3 x = R.col(0), lx = L.col(0);
  EXPECT_NEAR(std::atan2(lx.y(), lx.x()), std::atan2(x.y(), x.x()), 1e-12);
}

TEST(CandidateSampler, TheAltitudeBandRedrawsEndPointsOutsideIt) {
  const Camera cam;
  const VehicleState st = YawedState();  // at 1.5 m
  SamplingRange band;
  band.altitude_band = 0.5;
  // Round the goal's height, 1.4 m: about a third of the draws fall in the band, so 32 draws
  // all miss it with probability ~1e-6 and every kept draw lies in it.
  CandidateSampler s(cam, st, band, 3, 1.4);
  int draws_outside_unbanded = 0;
  CandidateSampler free(cam, st, SamplingRange{}, 3);
  for (int i = 0; i < 2000; ++i) {
    EXPECT_LE(std::fabs(s.Next().pf_W.z() - 1.4), 0.5);
    draws_outside_unbanded += std::fabs(free.Next().pf_W.z() - 1.4) > 0.5;
  }
  EXPECT_GT(draws_outside_unbanded, 1000);  // the band is a real constraint here
  // A band out of reach: the sampler gives up after kMaxBandDraws draws and keeps the last.
  CandidateSampler unreachable(cam, st, band, 11, 100.0), plain(cam, st, SamplingRange{}, 11);
  CandidateSample last;
  for (int k = 0; k < kMaxBandDraws; ++k) last = plain.Next();
  const CandidateSample kept = unreachable.Next();
  EXPECT_EQ(kept.pf_W, last.pf_W);
  EXPECT_EQ(kept.T, last.T);
}

}  // namespace
}  // namespace paplan::core
