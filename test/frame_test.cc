// FRAME.json (core/frame.h, SPEC §9): parsing, the depth image it names, and errors that name
// the field.
#include "paplan/core/frame.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "paplan/core/flatness.h"
#include "testing/run_command.h"

namespace paplan::core {
namespace {

using testing::TempDir;
using testing::WriteFile;

// A 16-bit millimetre image of the given size, a wall at 2 m with a few no-return pixels.
void WriteDepth(const std::filesystem::path& path, int w, int h, int type = CV_16UC1) {
  cv::Mat m(h, w, type, cv::Scalar(2000));
  if (type == CV_16UC1) {
    m.at<std::uint16_t>(0, 0) = 0;
    m.at<std::uint16_t>(1, 1) = 65535;
  }
  ASSERT_TRUE(cv::imwrite(path.string(), m));
}

nlohmann::json BaseFrame(const std::string& depth_path, int w = 160, int h = 120) {
  return nlohmann::json::parse(R"({
    "depth": {"path": "", "scale_m": 0.001},
    "camera": {"fx": 96.66, "fy": 96.66, "cx": 80, "cy": 60, "width": 160, "height": 120},
    "state": {"p": [1, 2, 1.5], "v": [1, 0, 0], "a": [0, 0, 0], "yaw": 0.3},
    "goal": [10, 0, 1.5],
    "features": [[5, 0, 1], [6, 1, 2]],
    "planner": {"radius_plan": 0.3, "invalid_depth": "max_range"}
  })")
      .patch(nlohmann::json::parse("[{\"op\": \"replace\", \"path\": \"/depth/path\", \"value\": \"" + depth_path +
                                   "\"}, {\"op\": \"replace\", \"path\": \"/camera/width\", \"value\": " +
                                   std::to_string(w) + "}, {\"op\": \"replace\", \"path\": \"/camera/height\", \"value\": " +
                                   std::to_string(h) + "}]"));
}

std::string ErrorOf(const nlohmann::json& j, const std::string& base) {
  auto f = ParseFrame(j, base);
  EXPECT_FALSE(f.ok());
  return f.ok() ? "" : f.status().message();
}

TEST(Frame, LoadsTheDepthRelativeToTheJsonFileWithThePlannersPolicy) {
  TempDir dir;
  WriteDepth(dir.path() / "d.png", 160, 120);
  WriteFile(dir.path() / "frame.json", BaseFrame("d.png").dump());
  auto f = LoadFrame((dir.path() / "frame.json").string());
  ASSERT_TRUE(f.ok()) << f.status().message();
  EXPECT_EQ(f->depth.width(), 160);
  EXPECT_FLOAT_EQ(f->depth.at(5, 5), 2.0f);
  EXPECT_EQ(f->depth.invalid_count(), 2);
  EXPECT_FLOAT_EQ(f->depth.at(0, 0), 20.0f);  // max_range from the planner block
  EXPECT_DOUBLE_EQ(f->planner.radius_plan, 0.3);
  EXPECT_EQ(f->features.size(), 2u);
  EXPECT_EQ(f->goal, Vec3(10, 0, 1.5));
  EXPECT_DOUBLE_EQ(f->yaw, 0.3);
  // Without R_WB the attitude follows from a and yaw (SPEC §3): hover, so a yawed identity.
  EXPECT_TRUE(f->state.R_WB.isApprox(AttitudeFromAcceleration(Vec3::Zero(), 0.3), 1e-12));
  EXPECT_NEAR(f->state.R_WB(0, 0), std::cos(0.3), 1e-12);
  // The capture pose of the camera: forward mount, at the body origin.
  EXPECT_TRUE(f->R_WC().isApprox(f->state.R_WB * ForwardCameraRotation(), 1e-12));
  EXPECT_EQ(f->t_WC(), Vec3(1, 2, 1.5));
  // An absolute path works from anywhere.
  auto abs = ParseFrame(BaseFrame((dir.path() / "d.png").string()), "/nonexistent");
  EXPECT_TRUE(abs.ok()) << abs.status().message();
}

TEST(Frame, TakesRwbWhenGivenAndDerivesTheYawFromIt) {
  TempDir dir;
  WriteDepth(dir.path() / "d.png", 160, 120);
  nlohmann::json j = BaseFrame("d.png");
  j["state"].erase("yaw");
  const double c = std::cos(0.7), s = std::sin(0.7);
  j["state"]["R_WB"] = {{c, -s, 0}, {s, c, 0}, {0, 0, 1}};
  auto f = ParseFrame(j, dir.path().string());
  ASSERT_TRUE(f.ok()) << f.status().message();
  EXPECT_NEAR(f->yaw, 0.7, 1e-12);
  EXPECT_NEAR(f->state.R_WB(1, 0), s, 1e-15);
}

TEST(Frame, BadFramesNameTheField) {
  TempDir dir;
  WriteDepth(dir.path() / "d.png", 160, 120);
  WriteDepth(dir.path() / "byte.png", 160, 120, CV_8UC1);
  WriteFile(dir.path() / "empty.png", "");
  WriteFile(dir.path() / "garbage.png", "this is not an image");
  const std::string base = dir.path().string();
  EXPECT_NE(ErrorOf(BaseFrame("missing.png"), base).find("depth.path"), std::string::npos);
  EXPECT_NE(ErrorOf(BaseFrame("empty.png"), base).find("depth.path"), std::string::npos);
  EXPECT_NE(ErrorOf(BaseFrame("garbage.png"), base).find("depth.path"), std::string::npos);
  const std::string type = ErrorOf(BaseFrame("byte.png"), base);
  EXPECT_NE(type.find("depth"), std::string::npos);
  EXPECT_NE(type.find("16UC1"), std::string::npos);
  EXPECT_NE(ErrorOf(BaseFrame("d.png", 640, 120), base).find("camera.width"), std::string::npos);
  EXPECT_NE(ErrorOf(BaseFrame("d.png", 160, 480), base).find("camera.height"), std::string::npos);
  for (const char* field : {"p", "v", "a"}) {
    nlohmann::json j = BaseFrame("d.png");
    j["state"].erase(field);
    EXPECT_NE(ErrorOf(j, base).find(std::string("state.") + field), std::string::npos) << field;
  }
  nlohmann::json no_attitude = BaseFrame("d.png");
  no_attitude["state"].erase("yaw");
  EXPECT_NE(ErrorOf(no_attitude, base).find("state.R_WB"), std::string::npos);
  nlohmann::json not_rotation = BaseFrame("d.png");
  not_rotation["state"]["R_WB"] = {{2, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  EXPECT_NE(ErrorOf(not_rotation, base).find("state.R_WB"), std::string::npos);
  nlohmann::json free_fall = BaseFrame("d.png");
  free_fall["state"]["a"] = {0, 0, -kGravity};
  EXPECT_NE(ErrorOf(free_fall, base).find("state.a"), std::string::npos);
  nlohmann::json no_path = BaseFrame("d.png");
  no_path["depth"].erase("path");
  EXPECT_NE(ErrorOf(no_path, base).find("depth.path"), std::string::npos);
  nlohmann::json bad_scale = BaseFrame("d.png");
  bad_scale["depth"]["scale_m"] = -1;
  EXPECT_NE(ErrorOf(bad_scale, base).find("depth.scale_m"), std::string::npos);
  nlohmann::json unknown = BaseFrame("d.png");
  unknown["stat"] = 1;
  EXPECT_NE(ErrorOf(unknown, base).find("stat"), std::string::npos);
  nlohmann::json bad_planner = BaseFrame("d.png");
  bad_planner["planner"]["invalid_depth"] = "sometimes";
  EXPECT_NE(ErrorOf(bad_planner, base).find("planner.invalid_depth"), std::string::npos);
  nlohmann::json no_goal = BaseFrame("d.png");
  no_goal.erase("goal");
  EXPECT_NE(ErrorOf(no_goal, base).find("goal"), std::string::npos);
  auto unreadable_json = LoadFrame((dir.path() / "nothing.json").string());
  ASSERT_FALSE(unreadable_json.ok());
  EXPECT_NE(unreadable_json.status().message().find("nothing.json"), std::string::npos);
}

TEST(Frame, ReadsAnOptionalVioCameraAndNamesItsFields) {
  TempDir dir;
  WriteDepth(dir.path() / "d.png", 160, 120);
  nlohmann::json j = BaseFrame("d.png");
  auto plain = ParseFrame(j, dir.path().string());
  ASSERT_TRUE(plain.ok()) << plain.status().message();
  EXPECT_FALSE(plain->vio_camera.has_value());
  j["vio_camera"] = nlohmann::json::parse(R"({"fx": 386, "fy": 386, "cx": 320, "cy": 240, "width": 640, "height": 480,
                                              "exposure_s": 0.02})");
  auto with = ParseFrame(j, dir.path().string());
  ASSERT_TRUE(with.ok()) << with.status().message();
  ASSERT_TRUE(with->vio_camera.has_value());
  EXPECT_EQ(with->vio_camera->width, 640);
  EXPECT_EQ(with->vio_camera->exposure_s, 0.02);
  EXPECT_EQ(with->camera.width, 160);  // the depth camera is unchanged
  j["vio_camera"]["fx"] = -1;
  EXPECT_NE(ErrorOf(j, dir.path().string()).find("vio_camera.fx"), std::string::npos);
  j["vio_camera"]["fx"] = 386;
  j["vio_camera"]["exposure_ms"] = 8;
  EXPECT_NE(ErrorOf(j, dir.path().string()).find("vio_camera.exposure_ms"), std::string::npos);
}

TEST(Frame, AcceptsAnImageWithEveryPixelInvalid) {
  // Not bad input: the invalid-depth policy decides what the frame means.
  TempDir dir;
  cv::Mat zeros(120, 160, CV_16UC1, cv::Scalar(0));
  ASSERT_TRUE(cv::imwrite((dir.path() / "z.png").string(), zeros));
  auto f = ParseFrame(BaseFrame("z.png"), dir.path().string());
  ASSERT_TRUE(f.ok()) << f.status().message();
  EXPECT_EQ(f->depth.invalid_count(), 160 * 120);
}

TEST(Frame, ReadsA32BitMetreImage) {
  TempDir dir;
  cv::Mat m(120, 160, CV_32FC1, cv::Scalar(2.5f));
  ASSERT_TRUE(cv::imwrite((dir.path() / "m.tiff").string(), m));
  auto f = ParseFrame(BaseFrame("m.tiff"), dir.path().string());
  ASSERT_TRUE(f.ok()) << f.status().message();
  EXPECT_FLOAT_EQ(f->depth.at(3, 4), 2.5f);
}

// state.q_WB and the projection of a nearly orthonormal R_WB (core/frame.h).
Mat3 YawPitch(double yaw, double pitch) {
  return (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY())).toRotationMatrix();
}

TEST(Frame, ReadsQwbAsWxyzAndNormalisesIt) {
  TempDir dir;
  WriteDepth(dir.path() / "d.png", 160, 120);
  nlohmann::json j = BaseFrame("d.png");
  j["state"].erase("yaw");
  const Eigen::Quaterniond q(YawPitch(0.7, 0.2));
  j["state"]["q_WB"] = {2.0 * q.w(), 2.0 * q.x(), 2.0 * q.y(), 2.0 * q.z()};  // not unit: normalised on read
  auto f = ParseFrame(j, dir.path().string());
  ASSERT_TRUE(f.ok()) << f.status().message();
  EXPECT_TRUE(f->state.R_WB.isApprox(YawPitch(0.7, 0.2), 1e-12)) << f->state.R_WB;
  EXPECT_NEAR(f->yaw, 0.7, 1e-12);
}

TEST(Frame, ProjectsAnRwbOrthonormalTo1e4OntoTheNearestRotationWithOneNote) {
  TempDir dir;
  WriteDepth(dir.path() / "d.png", 160, 120);
  nlohmann::json j = BaseFrame("d.png");
  const Mat3 R = YawPitch(0.4, -0.1);
  Mat3 off = R;
  off(0, 1) += 1.5e-4;  // as the kitchen poses of the real RGB-D frames
  off(2, 0) -= 1e-4;
  j["state"]["R_WB"] = {{off(0, 0), off(0, 1), off(0, 2)}, {off(1, 0), off(1, 1), off(1, 2)}, {off(2, 0), off(2, 1), off(2, 2)}};
  ::testing::internal::CaptureStderr();
  auto f = ParseFrame(j, dir.path().string());
  auto g = ParseFrame(j, dir.path().string());
  const std::string err = ::testing::internal::GetCapturedStderr();
  ASSERT_TRUE(f.ok()) << f.status().message();
  ASSERT_TRUE(g.ok()) << g.status().message();
  const Mat3& P = f->state.R_WB;
  EXPECT_TRUE((P.transpose() * P - Mat3::Identity()).isZero(1e-12)) << P;
  EXPECT_NEAR(P.determinant(), 1.0, 1e-12);
  EXPECT_LT((P - R).cwiseAbs().maxCoeff(), 2e-4);  // the nearest rotation, not some other one
  // One note per process, naming the field (another test of this binary may have printed it).
  EXPECT_LE(std::count(err.begin(), err.end(), '\n'), 1) << err;
  if (!err.empty()) {
    EXPECT_NE(err.find("state.R_WB"), std::string::npos) << err;
  }
}

TEST(Frame, RejectsAnRwbFartherThan1e3FromARotationOrAReflection) {
  TempDir dir;
  WriteDepth(dir.path() / "d.png", 160, 120);
  nlohmann::json j = BaseFrame("d.png");
  j["state"]["R_WB"] = {{1, 0.01, 0}, {0, 1, 0}, {0, 0, 1}};
  EXPECT_NE(ErrorOf(j, dir.path().string()).find("state.R_WB: must be a rotation"), std::string::npos);
  j["state"]["R_WB"] = {{1, 0, 0}, {0, 1, 0}, {0, 0, -1}};  // orthonormal, det -1
  EXPECT_NE(ErrorOf(j, dir.path().string()).find("state.R_WB: must be a rotation"), std::string::npos);
}

TEST(Frame, BadQwbNamesTheField) {
  TempDir dir;
  WriteDepth(dir.path() / "d.png", 160, 120);
  nlohmann::json j = BaseFrame("d.png");
  j["state"]["q_WB"] = {1, 0, 0};
  EXPECT_EQ(ErrorOf(j, dir.path().string()).rfind("state.q_WB: expected [w, x, y, z]", 0), 0u);
  j["state"]["q_WB"] = {0, 0, 0, 0};
  EXPECT_EQ(ErrorOf(j, dir.path().string()).rfind("state.q_WB: must be a non-zero quaternion", 0), 0u);
  j["state"]["q_WB"] = {1, 0, "x", 0};
  EXPECT_EQ(ErrorOf(j, dir.path().string()).rfind("state.q_WB[2]: expected a number", 0), 0u);
  j["state"]["q_WB"] = {1, 0, 0, 0};
  j["state"]["R_WB"] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  EXPECT_EQ(ErrorOf(j, dir.path().string()).rfind("state.q_WB: give either R_WB or q_WB", 0), 0u);
}

TEST(Frame, StateMagnitudesAreBoundedAndNamed) {
  TempDir dir;
  WriteDepth(dir.path() / "d.png", 160, 120);
  nlohmann::json j = BaseFrame("d.png");
  j["state"]["v"] = {1e300, 0, 0};
  EXPECT_EQ(ErrorOf(j, dir.path().string()).rfind("state.v[0]: must be in [-100, 100]", 0), 0u)
      << ErrorOf(j, dir.path().string());
  j = BaseFrame("d.png");
  j["state"]["a"] = {0, 0, -1e5};
  EXPECT_EQ(ErrorOf(j, dir.path().string()).rfind("state.a[2]", 0), 0u);
  j = BaseFrame("d.png");
  j["state"]["p"] = {0, 1e7, 0};
  EXPECT_EQ(ErrorOf(j, dir.path().string()).rfind("state.p[1]", 0), 0u);
  j = BaseFrame("d.png");
  j["features"].push_back({0, 0, 1e300});
  EXPECT_EQ(ErrorOf(j, dir.path().string()).rfind("features[2][2]", 0), 0u);
  j = BaseFrame("d.png");
  j["state"]["yaw"] = 1e300;
  EXPECT_EQ(ErrorOf(j, dir.path().string()).rfind("state.yaw", 0), 0u);
}

TEST(Frame, TooManyFeaturesIsBadInput) {
  TempDir dir;
  WriteDepth(dir.path() / "d.png", 160, 120);
  nlohmann::json j = BaseFrame("d.png");
  j["features"] = nlohmann::json::array();
  for (int i = 0; i < 1001; ++i) j["features"].push_back({5, 0, 1});
  EXPECT_EQ(ErrorOf(j, dir.path().string()).rfind("features: 1001 points, more than the limit of 1000", 0), 0u)
      << ErrorOf(j, dir.path().string());
}

}  // namespace
}  // namespace paplan::core
