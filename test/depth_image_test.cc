#include "paplan/core/depth_image.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "testing/run_command.h"

namespace paplan::core {
namespace {

cv::Mat SmallMillimetres() {
  cv::Mat m(2, 3, CV_16UC1);
  m.at<std::uint16_t>(0, 0) = 1000;
  m.at<std::uint16_t>(0, 1) = 0;      // no return
  m.at<std::uint16_t>(0, 2) = 65535;  // saturated / far
  m.at<std::uint16_t>(1, 0) = 2500;
  m.at<std::uint16_t>(1, 1) = 3000;
  m.at<std::uint16_t>(1, 2) = 1;
  return m;
}

TEST(DepthImage, ReadsMillimetresAndMarksInvalidPixelsOccupiedByDefault) {
  auto img = DepthImage::FromMat(SmallMillimetres(), 1e-3, DepthPolicy{});
  ASSERT_TRUE(img.ok()) << img.status().message();
  EXPECT_EQ(img->width(), 3);
  EXPECT_EQ(img->height(), 2);
  EXPECT_FLOAT_EQ(img->at(0, 0), 1.0f);
  EXPECT_FLOAT_EQ(img->at(0, 1), 2.5f);
  EXPECT_FALSE(img->valid(1, 0));
  EXPECT_FALSE(img->valid(2, 0));
  EXPECT_FLOAT_EQ(img->at(1, 0), 0.5f);
  EXPECT_FLOAT_EQ(img->at(2, 0), 0.5f);
  EXPECT_EQ(img->invalid_count(), 2);
}

TEST(DepthImage, AppliesEachInvalidDepthPolicy) {
  DepthPolicy p;
  p.invalid = InvalidDepthPolicy::kMaxRange;
  p.max_range_m = 12.0;
  auto img = DepthImage::FromMat(SmallMillimetres(), 1e-3, p);
  ASSERT_TRUE(img.ok());
  EXPECT_FLOAT_EQ(img->at(1, 0), 12.0f);
  p.invalid = InvalidDepthPolicy::kFree;
  img = DepthImage::FromMat(SmallMillimetres(), 1e-3, p);
  ASSERT_TRUE(img.ok());
  EXPECT_TRUE(std::isinf(img->at(2, 0)));
  p.invalid = InvalidDepthPolicy::kOccupied;
  p.invalid_depth_m = 0.75;
  img = DepthImage::FromMat(SmallMillimetres(), 1e-3, p);
  EXPECT_FLOAT_EQ(img->at(1, 0), 0.75f);
}

TEST(DepthImage, ReadsFloatMetresWithNaNInvalid) {
  cv::Mat m(1, 2, CV_32FC1);
  m.at<float>(0, 0) = 1.25f;
  m.at<float>(0, 1) = std::nanf("");
  auto img = DepthImage::FromMat(m, 1.0, DepthPolicy{});
  ASSERT_TRUE(img.ok());
  EXPECT_FLOAT_EQ(img->at(0, 0), 1.25f);
  EXPECT_FALSE(img->valid(1, 0));
}

TEST(DepthImage, RejectsWrongPixelTypeEmptyImageAndMissingFile) {
  auto r = DepthImage::FromMat(cv::Mat(4, 4, CV_8UC1, cv::Scalar(3)), 1e-3, DepthPolicy{});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("depth"), std::string::npos);
  EXPECT_NE(r.status().message().find("8UC1"), std::string::npos) << r.status().message();
  r = DepthImage::FromMat(cv::Mat(), 1e-3, DepthPolicy{});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("empty"), std::string::npos);
  r = DepthImage::Load("/nonexistent/depth.png", 1e-3, DepthPolicy{});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("depth.path"), std::string::npos);
}

TEST(DepthImage, RejectsAFileThatIsNotAnImage) {
  testing::TempDir dir;
  const auto path = dir.path() / "depth.png";
  testing::WriteFile(path, "not a png");
  const auto r = DepthImage::Load(path.string(), 1e-3, DepthPolicy{});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("depth.path"), std::string::npos);
}

TEST(DepthImage, LoadsARealSensorFrame) {
  const std::filesystem::path path = std::filesystem::path(PAPLAN_DATA_DIR) / "rgbd-frames/frame-000150.depth.png";
  ASSERT_TRUE(std::filesystem::exists(path)) << "real RGB-D frame missing: " << path << " (ships in test/data)";
  auto img = DepthImage::Load(path.string(), 1e-3, DepthPolicy{});
  ASSERT_TRUE(img.ok()) << img.status().message();
  EXPECT_EQ(img->width(), 640);
  EXPECT_EQ(img->height(), 480);
  const double invalid_fraction = static_cast<double>(img->invalid_count()) / (640.0 * 480.0);
  std::printf("frame-000150: %.1f%% invalid pixels\n", 100.0 * invalid_fraction);
  EXPECT_GT(invalid_fraction, 0.01);
  EXPECT_LT(invalid_fraction, 0.5);
}

// The PNG header is checked before decoding (limits.h); libpng's own messages become the error.
TEST(DepthImage, DecodesA16BitPngExactlyAsOpenCvWritesIt) {
  testing::TempDir dir;
  const auto path = dir.path() / "d.png";
  cv::Mat m(7, 5, CV_16UC1);
  for (int v = 0; v < 7; ++v)
    for (int u = 0; u < 5; ++u) m.at<std::uint16_t>(v, u) = static_cast<std::uint16_t>(257 * u + 1000 * v + 1);
  ASSERT_TRUE(cv::imwrite(path.string(), m));
  auto img = DepthImage::Load(path.string(), 1e-3, DepthPolicy{}, 5, 7);
  ASSERT_TRUE(img.ok()) << img.status().message();
  for (int v = 0; v < 7; ++v)
    for (int u = 0; u < 5; ++u) EXPECT_FLOAT_EQ(img->at(u, v), static_cast<float>(m.at<std::uint16_t>(v, u) * 1e-3));
}

TEST(DepthImage, SizeAndPixelTypeComeFromTheHeaderBeforeDecoding) {
  testing::TempDir dir;
  const auto path = dir.path() / "d.png";
  ASSERT_TRUE(cv::imwrite(path.string(), cv::Mat(12, 16, CV_16UC1, cv::Scalar(1000))));
  auto r = DepthImage::Load(path.string(), 1e-3, DepthPolicy{}, 160, 12);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message().rfind("camera.width: 160 does not match the depth image width 16", 0), 0u)
      << r.status().message();
  r = DepthImage::Load(path.string(), 1e-3, DepthPolicy{}, 16, 120);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message().rfind("camera.height", 0), 0u) << r.status().message();
  // A header that declares 30000 × 30000 pixels, and no pixel data: never decoded.
  std::string png = testing::ReadFile(path);
  png[16] = png[20] = 0;
  png[17] = png[21] = 0;
  png[18] = png[22] = 0x75;  // 30000 = 0x7530
  png[19] = png[23] = 0x30;
  testing::WriteFile(path, png);
  r = DepthImage::Load(path.string(), 1e-3, DepthPolicy{});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("30000 x 30000"), std::string::npos) << r.status().message();
  ASSERT_TRUE(cv::imwrite(path.string(), cv::Mat(4, 4, CV_8UC3, cv::Scalar(1, 2, 3))));
  r = DepthImage::Load(path.string(), 1e-3, DepthPolicy{});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("8-bit RGB"), std::string::npos) << r.status().message();
}

TEST(DepthImage, ACorruptPngIsOneErrorWithLibpngsReason) {
  testing::TempDir dir;
  const auto path = dir.path() / "d.png";
  ASSERT_TRUE(cv::imwrite(path.string(), cv::Mat(40, 40, CV_16UC1, cv::Scalar(1234))));
  std::string png = testing::ReadFile(path);
  png[png.size() - 20] = static_cast<char>(png[png.size() - 20] ^ 0xFF);  // inside IDAT: a CRC error
  testing::WriteFile(path, png);
  const auto r = DepthImage::Load(path.string(), 1e-3, DepthPolicy{});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message().rfind("depth.path: cannot decode image: ", 0), 0u) << r.status().message();
  EXPECT_EQ(r.status().message().find('\n'), std::string::npos);
}

TEST(DepthImage, PixelsBeyondTheDepthLimitAreInvalid) {
  const auto img = DepthImage::FromMetres(3, 1, {2.0f, 5000.0f, 1e30f}, DepthPolicy{});
  EXPECT_TRUE(img.valid(0, 0));
  EXPECT_FALSE(img.valid(1, 0));
  EXPECT_FALSE(img.valid(2, 0));
  EXPECT_FLOAT_EQ(img.at(2, 0), 0.5f);  // the occupied policy's depth
}

}  // namespace
}  // namespace paplan::core
