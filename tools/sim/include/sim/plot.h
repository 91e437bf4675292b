// PNG plots drawn with OpenCV (docs/simulator.md, "Metrics": the figures).
//
// A PlotCanvas is a white image with one set of axes: a frame, "nice" ticks (1, 2, 5 × 10^k)
// with labels, light grid lines, a title, an x label and a y label written upwards. Data
// coordinates map linearly to pixels (optionally with equal scales on both axes, for maps).
// Colours are OpenCV BGR.
#pragma once

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "paplan/core/status.h"
#include "paplan/core/types.h"
#include "sim/world.h"

namespace paplan::sim {

struct Axes {
  double x_min = 0.0, x_max = 1.0, y_min = 0.0, y_max = 1.0;
  std::string title, x_label, y_label;
  bool equal_aspect = false;  // one metre is as long on both axes (top-down maps)
  // Logarithmic x axis (x_min > 0 required; the canvas maps log10 x linearly). Ticks at the
  // decades, and at 2 and 5 × 10^k when the range spans fewer than three decades.
  bool log_x = false;
};

// Tick positions in [lo, hi] at a 1/2/5 × 10^k step giving about `target` ticks.
std::vector<double> NiceTicks(double lo, double hi, int target);
// Tick positions of a logarithmic axis over [lo, hi] (0 < lo < hi): every 10^k inside, plus
// 2 and 5 × 10^k when fewer than three decades are inside.
std::vector<double> LogTicks(double lo, double hi);

class PlotCanvas {
 public:
  PlotCanvas(int width, int height, const Axes& axes);

  // The pixel of a data point (sub-pixel precision is dropped).
  cv::Point ToPixel(double x, double y) const;
  // The plotting rectangle in pixels.
  cv::Rect PlotArea() const { return area_; }
  double PixelsPerUnitX() const { return sx_; }

  // Everything below clips to the plotting rectangle.
  void Polyline(const std::vector<core::Vec2>& points, const cv::Scalar& color, int thickness = 2);
  void Dots(const std::vector<core::Vec2>& points, const cv::Scalar& color, int radius_px = 1);
  void Disc(const core::Vec2& center, double radius, const cv::Scalar& color);  // radius in data units
  void Box(const core::Vec2& lo, const core::Vec2& hi, const cv::Scalar& color);
  void Segment(const core::Vec2& a, const core::Vec2& b, const cv::Scalar& color, int thickness);
  void Marker(const core::Vec2& p, const cv::Scalar& color, int marker_type, int size_px = 14);
  // A legend box in the top-right corner of the plotting rectangle.
  void Legend(const std::vector<std::pair<std::string, cv::Scalar>>& entries);

  const cv::Mat& image() const { return image_; }
  core::Status Write(const std::string& path) const;

 private:
  void DrawAxes(const Axes& axes);
  cv::Mat image_;
  cv::Mat plot_;  // a view of image_ restricted to the plotting rectangle
  double X(double x) const { return log_x_ ? std::log10(x) : x; }  // the linear coordinate of x
  cv::Rect area_;
  bool log_x_ = false;
  double x0_, y0_, sx_, sy_;  // pixel = area origin + (X(x) − x0) sx, bottom − (y − y0) sy
};

// One line of a time-series plot.
struct Series {
  std::string label;  // "" for no legend entry
  cv::Scalar color;
  std::vector<double> x, y;  // NaN y values break the line
};

// A line plot of the series, axes fitted to the data (y from 0 when all y >= 0).
core::Status PlotTimeSeries(const std::string& path, const std::string& title, const std::string& x_label,
                            const std::string& y_label, const std::vector<Series>& series);

// One panel of PlotPanels: a line plot with its axes fitted to the data as in PlotTimeSeries.
// log_x fits a logarithmic x axis to the positive x values (non-positive ones are dropped);
// markers draws a dot on every data point (for a handful of points, e.g. a parameter sweep).
struct LinePanel {
  std::string title, x_label, y_label;
  std::vector<Series> series;
  bool log_x = false;
  bool markers = false;
};

// The panels stacked top to bottom in one PNG, each 960 × 520 px.
core::Status PlotPanels(const std::string& path, const std::vector<LinePanel>& panels);

// A map seen from above: obstacles (grey), landmarks (small blue dots), the paths (x, y of the
// series), the start (circle) and the goal (star), over world.plot_min … plot_max.
core::Status PlotTopDown(const std::string& path, const World& world, const std::string& title,
                         const std::vector<Series>& paths);

}  // namespace paplan::sim
