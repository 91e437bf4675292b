#include "paplan/core/candidate_sampler.h"

#include <gtest/gtest.h>

namespace paplan::core {
namespace {

VehicleState SomeState() {
  VehicleState s;
  s.p = Vec3(1.0, 2.0, 1.5);
  s.v = Vec3(0.5, 0.0, 0.0);
  s.R_WB = Eigen::AngleAxisd(0.6, Vec3::UnitZ()).toRotationMatrix();
  return s;
}

TEST(CandidateSampler, TheSameSeedReproducesTheBatchExactly) {
  const Camera cam;
  CandidateSampler a(cam, SomeState(), SamplingRange{}, 99), b(cam, SomeState(), SamplingRange{}, 99),
      c(cam, SomeState(), SamplingRange{}, 100);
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
  const VehicleState st = SomeState();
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

}  // namespace
}  // namespace paplan::core
