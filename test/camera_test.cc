#include "paplan/core/camera.h"

#include <gtest/gtest.h>

namespace paplan::core {
namespace {

TEST(Camera, DefaultsAreTheD455LikeCameraLookingForward) {
  const Camera c;
  EXPECT_TRUE(c.Validate().ok());
  EXPECT_EQ(c.width, 640);
  EXPECT_EQ(c.height, 480);
  EXPECT_EQ(c.fx, 386.0);
  EXPECT_EQ(c.sigma_px, 3.0);
  EXPECT_EQ(c.exposure_s, 0.008);
  // Camera z (optical axis) is body x; camera x (right) is body −y; camera y (down) is body −z.
  EXPECT_LT((c.R_BC * Vec3::UnitZ() - Vec3::UnitX()).norm(), 1e-15);
  EXPECT_LT((c.R_BC * Vec3::UnitX() + Vec3::UnitY()).norm(), 1e-15);
  EXPECT_LT((c.R_BC * Vec3::UnitY() + Vec3::UnitZ()).norm(), 1e-15);
}

TEST(Camera, DeprojectInvertsProject) {
  const Camera c;
  const Vec3 p = c.Deproject(100.5, 400.25, 2.5);
  EXPECT_DOUBLE_EQ(p.z(), 2.5);
  const Vec2 uv = c.Project(p);
  EXPECT_NEAR(uv.x(), 100.5, 1e-12);
  EXPECT_NEAR(uv.y(), 400.25, 1e-12);
}

TEST(Camera, RejectsANonRotationMount) {
  Camera c;
  c.R_BC = Mat3::Identity() * 2.0;
  Status s = c.Validate();
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("camera.R_BC"), std::string::npos) << s.message();
  c.R_BC = Mat3::Identity();
  c.R_BC(0, 0) = -1.0;  // a reflection: orthonormal but det −1
  s = c.Validate();
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("R_BC"), std::string::npos);
}

TEST(Camera, RejectsBadIntrinsicsNamingTheField) {
  Camera c;
  c.fy = -1.0;
  EXPECT_NE(c.Validate().message().find("camera.fy"), std::string::npos);
  c = Camera();
  c.z_max = 0.05;
  EXPECT_NE(c.Validate().message().find("camera.z_max"), std::string::npos);
  c = Camera();
  c.width = 0;
  EXPECT_NE(c.Validate("frame.camera").message().find("frame.camera.width"), std::string::npos);
}

}  // namespace
}  // namespace paplan::core
