// `paplan verify FRAME.json --candidates N --seed S` (SPEC §9): the output contract,
// soundness on a RAPPIDS scene and a real frame, and bad input (exit 2, one stderr line naming
// the field, nothing on stdout).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include <Eigen/SVD>

#include "testing/rappids_scenes.h"
#include "testing/run_command.h"

namespace paplan {
namespace {

using nlohmann::json;

class VerifyCommand : public ::testing::Test {
 protected:
  // A RAPPIDS scene as a 16-bit PNG, with its FRAME.json: camera = world frame (R_BC = I), end
  // points drawn in the middle of the view where free space is possible with r = 0.46 m.
  void SetUp() override {
    const testing::RappidsScene scene = testing::RappidsSceneGenerator(11).Next();  // a bar cuts a corner of the free window
    cv::Mat m(scene.height, scene.width, CV_16UC1);
    for (int v = 0; v < scene.height; ++v)
      for (int u = 0; u < scene.width; ++u) m.at<std::uint16_t>(v, u) = scene.raw[static_cast<std::size_t>(v) * scene.width + u];
    ASSERT_TRUE(cv::imwrite((dir_.path() / "scene.png").string(), m));
    frame_ = json{{"depth", {{"path", "scene.png"}, {"scale_m", 0.001}}},
                  {"camera", {{"fx", scene.camera.fx}, {"fy", scene.camera.fy}, {"cx", 80}, {"cy", 60},
                              {"width", 160}, {"height", 120},
                              {"R_BC", {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}}}},
                  {"state", {{"p", {0, 0, 0}}, {"v", {0, 0, 2}}, {"a", {0, 0, 0}},
                             {"R_WB", {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}}}},
                  {"goal", {0, 0, 10}},
                  {"features", json::array()},
                  {"planner", {{"invalid_depth", "max_range"}, {"depth_range", {1.5, 3.0}}, {"T_range", {2.0, 3.0}},
                               {"edge_margin_px", 45}}}};
  }

  testing::CommandResult Verify(const json& frame, const std::string& args) {
    const auto path = dir_.path() / "frame.json";
    testing::WriteFile(path, frame.dump());
    return testing::RunCommand(std::string(PAPLAN_BINARY) + " verify '" + path.string() + "' " + args, dir_.path());
  }

  void ExpectBadInput(const json& frame, const std::string& args, const std::string& field) {
    const testing::CommandResult r = Verify(frame, args);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_NE(r.err.find(field), std::string::npos) << "stderr: " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }

  testing::TempDir dir_;
  json frame_;
};

TEST_F(VerifyCommand, PrintsTheSixCountsWithNoFalseAccept) {
  const testing::CommandResult r = Verify(frame_, "--candidates 400 --seed 3");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json out = json::parse(r.out);
  EXPECT_EQ(out.size(), 6u);
  for (const char* key : {"trajectories", "both_free", "false_accept", "conservative_reject", "both_collide",
                          "max_violation_m"})
    EXPECT_TRUE(out.contains(key)) << key;
  EXPECT_EQ(out["trajectories"], 400);
  EXPECT_EQ(out["false_accept"], 0);
  EXPECT_EQ(out["both_free"].get<int>() + out["false_accept"].get<int>() + out["conservative_reject"].get<int>() +
                out["both_collide"].get<int>(),
            400);
  EXPECT_GT(out["both_free"].get<int>(), 0);
  EXPECT_GE(out["max_violation_m"].get<double>(), 0.0);
  std::printf("verify on a RAPPIDS scene: %s\n", out.dump().c_str());
  // A seed reproduces the result; another seed draws other candidates.
  const testing::CommandResult again = Verify(frame_, "--candidates 400 --seed 3 --backend scalar");
  EXPECT_EQ(again.out, r.out);
  EXPECT_NE(Verify(frame_, "--candidates 400 --seed 4").out, r.out);
}

TEST_F(VerifyCommand, BadFramesExitTwoNamingTheField) {
  json missing = frame_;
  missing["depth"]["path"] = "nope.png";
  ExpectBadInput(missing, "--candidates 5", "depth.path");
  testing::WriteFile(dir_.path() / "empty.png", "");
  json empty = frame_;
  empty["depth"]["path"] = "empty.png";
  ExpectBadInput(empty, "--candidates 5", "depth.path");
  ASSERT_TRUE(cv::imwrite((dir_.path() / "byte.png").string(), cv::Mat(120, 160, CV_8UC1, cv::Scalar(9))));
  json byte = frame_;
  byte["depth"]["path"] = "byte.png";
  ExpectBadInput(byte, "--candidates 5", "depth");
  json wide = frame_;
  wide["camera"]["width"] = 640;
  ExpectBadInput(wide, "--candidates 5", "camera.width");
  json tall = frame_;
  tall["camera"]["height"] = 480;
  ExpectBadInput(tall, "--candidates 5", "camera.height");
  json no_v = frame_;
  no_v["state"].erase("v");
  ExpectBadInput(no_v, "--candidates 5", "state.v");
  ExpectBadInput(frame_, "--candidates 5 --backend vulkan", "--backend");
  ExpectBadInput(frame_, "--candidates -1", "--candidates");
  const testing::CommandResult no_file =
      testing::RunCommand(std::string(PAPLAN_BINARY) + " verify '" + (dir_.path() / "none.json").string() + "'", dir_.path());
  EXPECT_EQ(no_file.exit_code, 2);
  EXPECT_NE(no_file.err.find("none.json"), std::string::npos);
}

TEST_F(VerifyCommand, AllPixelsInvalidIsAFrameThePolicyDecides) {
  ASSERT_TRUE(cv::imwrite((dir_.path() / "zeros.png").string(), cv::Mat(120, 160, CV_16UC1, cv::Scalar(0))));
  json zeros = frame_;
  zeros["depth"]["path"] = "zeros.png";
  zeros["planner"]["invalid_depth"] = "occupied";
  const testing::CommandResult r = Verify(zeros, "--candidates 50 --seed 1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("every pixel is invalid"), std::string::npos);
  const json out = json::parse(r.out);
  EXPECT_EQ(out["both_collide"], 50);  // a wall at 0.5 m: nothing reaches 1.5 m
}

TEST(VerifyCommandRealFrame, NoFalseAcceptOnARealDepthFrame) {
  const std::filesystem::path dir = std::filesystem::path(PAPLAN_DATA_DIR) / "rgbd-frames";
  ASSERT_TRUE(std::filesystem::exists(dir / "frame-000170.depth.png"))
      << "real RGB-D frame missing in " << dir << " (ships in test/data/rgbd-frames)";
  // The camera pose from the data set (camera-to-world, x right, y down, z forward); the body
  // carries the forward mount, so R_WB = R_WC R_BCᵀ.
  std::ifstream pose_file(dir / "frame-000170.pose.txt");
  double T[4][4];
  for (auto& row : T)
    for (double& x : row) pose_file >> x;
  Eigen::Matrix3d M;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) M(i, j) = T[i][j];
  // The file has 8 digits: project onto the nearest rotation.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d R_WC = svd.matrixU() * svd.matrixV().transpose();
  Eigen::Matrix3d R_BC;
  R_BC.col(0) = Eigen::Vector3d(0, -1, 0);
  R_BC.col(1) = Eigen::Vector3d(0, 0, -1);
  R_BC.col(2) = Eigen::Vector3d(1, 0, 0);
  const Eigen::Matrix3d R_WB = R_WC * R_BC.transpose();
  const Eigen::Vector3d v = R_WC * Eigen::Vector3d(0.1, 0.0, 1.0);
  json rwb = json::array();
  for (int i = 0; i < 3; ++i) rwb.push_back({R_WB(i, 0), R_WB(i, 1), R_WB(i, 2)});
  const json frame{{"depth", {{"path", (dir / "frame-000170.depth.png").string()}, {"scale_m", 0.001}}},
                   {"camera", {{"fx", 585}, {"fy", 585}, {"cx", 320}, {"cy", 240}, {"width", 640}, {"height", 480}}},
                   {"state", {{"p", {T[0][3], T[1][3], T[2][3]}}, {"v", {v.x(), v.y(), v.z()}}, {"a", {0, 0, 0}},
                              {"R_WB", rwb}}},
                   {"goal", {0, 0, 0}},
                   {"features", json::array()},
                   {"planner", {{"radius_plan", 0.26}, {"invalid_depth", "max_range"}, {"depth_range", {1.0, 2.5}}}}};
  testing::TempDir tmp;
  testing::WriteFile(tmp.path() / "frame.json", frame.dump());
  const testing::CommandResult r = testing::RunCommand(
      std::string(PAPLAN_BINARY) + " verify '" + (tmp.path() / "frame.json").string() + "' --candidates 300 --seed 7",
      tmp.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json out = json::parse(r.out);
  EXPECT_EQ(out["false_accept"], 0);
  std::printf("verify on frame-000170: %s\n%s", out.dump().c_str(), r.err.c_str());
}

}  // namespace
}  // namespace paplan
