// Tests of tools/sim/plot.cc: ticks, the data-to-pixel mapping and the PNG plots.
#include "sim/plot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

namespace paplan::sim {
namespace {

int CountColor(const cv::Mat& img, const cv::Scalar& bgr, int tol = 0) {
  int n = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const cv::Vec3b p = img.at<cv::Vec3b>(y, x);
      bool same = true;
      for (int c = 0; c < 3; ++c) same = same && std::abs(p[c] - static_cast<int>(bgr[c])) <= tol;
      n += same ? 1 : 0;
    }
  return n;
}

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("paplan_sim_plot_" + name)).string();
}

TEST(SimPlot, NiceTicksUseOneTwoFiveSteps) {
  EXPECT_EQ(NiceTicks(0.0, 7.3, 4), (std::vector<double>{0.0, 2.0, 4.0, 6.0}));
  const std::vector<double> t = NiceTicks(-0.013, 0.042, 6);
  ASSERT_GE(t.size(), 5u);
  EXPECT_NEAR(t[1] - t[0], 0.01, 1e-15);
  EXPECT_NEAR(t.front(), -0.01, 1e-15);
  EXPECT_TRUE(NiceTicks(1.0, 1.0, 5).empty());
}

TEST(SimPlot, LogTicksAreTheDecadesOrOneTwoFiveWhenFewDecadesAreInside) {
  EXPECT_EQ(LogTicks(0.04, 25.0), (std::vector<double>{0.1, 1.0, 10.0}));
  EXPECT_EQ(LogTicks(0.3, 30.0), (std::vector<double>{0.5, 1.0, 2.0, 5.0, 10.0, 20.0}));
  EXPECT_EQ(LogTicks(0.05, 20.0), (std::vector<double>{0.1, 1.0, 10.0}));
  EXPECT_TRUE(LogTicks(0.0, 1.0).empty());
  EXPECT_TRUE(LogTicks(2.0, 1.0).empty());
}

TEST(SimPlot, ALogXAxisSpacesEveryDecadeEqually) {
  Axes a;
  a.x_min = 0.01;
  a.x_max = 100.0;
  a.log_x = true;
  const PlotCanvas c(900, 500, a);
  const cv::Rect r = c.PlotArea();
  EXPECT_EQ(c.ToPixel(0.01, 0.0).x, r.x);
  EXPECT_NEAR(c.ToPixel(100.0, 0.0).x, r.x + r.width, 1);
  const int d1 = c.ToPixel(1.0, 0.0).x - c.ToPixel(0.1, 0.0).x, d2 = c.ToPixel(10.0, 0.0).x - c.ToPixel(1.0, 0.0).x;
  EXPECT_NEAR(d1, r.width / 4.0, 1);
  EXPECT_NEAR(d1, d2, 1);
  // sqrt(10) is half-way between 1 and 10.
  EXPECT_NEAR(c.ToPixel(std::sqrt(10.0), 0.0).x, c.ToPixel(1.0, 0.0).x + d2 / 2.0, 1);
}

TEST(SimPlot, PanelsStackIntoOnePngWithMarkersOnALogAxis) {
  const cv::Scalar blue(190, 100, 20), red(40, 40, 215);
  Series a{"aware", blue, {0.05, 0.5, 2, 8, 20}, {2.4, 2.4, 2.3, 1.7, 1.3}};
  Series b{"agnostic", red, {0.05, 0.5, 2, 8, 20}, {2.3, 2.3, 2.3, 2.3, 2.3}};
  const std::string path = TempPath("panels.png");
  ASSERT_TRUE(PlotPanels(path, {{"w", "exposure [ms]", "rad/s", {a, b}, true, true},
                                {"v", "exposure [ms]", "m/s", {b}, true, true}})
                  .ok());
  const cv::Mat img = cv::imread(path);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 960);
  EXPECT_EQ(img.rows, 1040);
  // The top panel has both colours; the bottom one only the agnostic line.
  const cv::Mat top = img(cv::Rect(0, 0, 960, 520)), bottom = img(cv::Rect(0, 520, 960, 520));
  EXPECT_GT(CountColor(top, blue, 10), 200);
  EXPECT_GT(CountColor(top, red, 10), 200);
  EXPECT_LT(CountColor(bottom, blue, 10), 5);
  EXPECT_GT(CountColor(bottom, red, 10), 200);
  EXPECT_FALSE(PlotPanels(path, {}).ok());
  std::filesystem::remove(path);
}

TEST(SimPlot, DataMapsLinearlyOntoThePlotAreaWithEqualScalesForMaps) {
  Axes a;
  a.x_min = -2.0;
  a.x_max = 8.0;
  a.y_min = -1.0;
  a.y_max = 1.0;
  a.equal_aspect = true;
  const PlotCanvas c(800, 600, a);
  const cv::Rect r = c.PlotArea();
  EXPECT_EQ(c.ToPixel(-2.0, -1.0), cv::Point(r.x, r.y + r.height));
  EXPECT_NEAR(c.ToPixel(8.0, 1.0).x, r.x + r.width, 1);
  EXPECT_NEAR(c.ToPixel(8.0, 1.0).y, r.y, 1);
  // One metre is as many pixels across as up.
  const cv::Point o = c.ToPixel(0.0, 0.0), ex = c.ToPixel(1.0, 0.0), ey = c.ToPixel(0.0, 1.0);
  EXPECT_NEAR(ex.x - o.x, o.y - ey.y, 1);
}

TEST(SimPlot, APolylinePassesThroughItsPointsInItsColour) {
  Axes a;
  a.x_max = 10.0;
  a.y_max = 5.0;
  PlotCanvas c(900, 500, a);
  const cv::Scalar red(0, 0, 255);
  c.Polyline({Vec2(1.0, 1.0), Vec2(9.0, 4.0)}, red, 3);
  const cv::Point mid = c.ToPixel(5.0, 2.5);
  const cv::Vec3b p = c.image().at<cv::Vec3b>(mid);
  EXPECT_EQ(p, cv::Vec3b(0, 0, 255));
  // NaN points break the line instead of drawing to nowhere.
  PlotCanvas d(900, 500, a);
  d.Polyline({Vec2(1.0, 1.0), Vec2(5.0, std::nan("")), Vec2(9.0, 4.0)}, red, 3);
  EXPECT_EQ(CountColor(d.image(), red), 0);
}

TEST(SimPlot, TimeSeriesAndTopDownPlotsAreWrittenAsReadablePngs) {
  Series a{"aware", cv::Scalar(190, 100, 20), {0, 1, 2, 3}, {5, 7, 6, 8}};
  Series b{"agnostic", cv::Scalar(40, 40, 215), {0, 1, 2, 3}, {4, 3, std::nan(""), 2}};
  const std::string ts = TempPath("series.png");
  ASSERT_TRUE(PlotTimeSeries(ts, "features", "time [s]", "features", {a, b}).ok());
  const cv::Mat img = cv::imread(ts);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 960);
  EXPECT_GT(CountColor(img, a.color, 10), 200);
  EXPECT_GT(CountColor(img, b.color, 10), 100);

  World w("one box");
  w.AddPlane(HorizontalPlane(Vec3(2.0, 0.0, 0.0), 5.0, 5.0, true), 2.0, "floor", false);
  Box box;
  box.center = Vec3(2.0, 0.0, 1.0);
  box.half = Vec3(0.5, 0.5, 1.0);
  w.AddBox(box, 0.0, "box");
  ASSERT_TRUE(w.Build(1).ok());
  w.plot_min = Vec2(-1.0, -2.0);
  w.plot_max = Vec2(5.0, 2.0);
  Series path{"path", cv::Scalar(30, 150, 30), {0.0, 2.0, 4.0}, {0.0, 1.2, 0.0}};
  const std::string td = TempPath("top.png");
  ASSERT_TRUE(PlotTopDown(td, w, "top", {path}).ok());
  const cv::Mat top = cv::imread(td);
  ASSERT_FALSE(top.empty());
  // The 1 m × 1 m box covers about (pixels per metre)² pixels in obstacle grey.
  const int grey = CountColor(top, cv::Scalar(140, 140, 140));
  const double ppm = (top.cols - 110) / 6.0;
  EXPECT_GT(grey, 0.6 * ppm * ppm);
  EXPECT_LT(grey, 1.4 * ppm * ppm + 400);  // + the legend swatch
  EXPECT_GT(CountColor(top, cv::Scalar(215, 160, 90)), 20) << "landmarks";
  EXPECT_GT(CountColor(top, path.color, 10), 100) << "the path";
  EXPECT_FALSE(PlotTimeSeries("/nonexistent-dir/x.png", "", "", "", {a}).ok());
}

}  // namespace
}  // namespace paplan::sim
