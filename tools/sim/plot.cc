#include "sim/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace paplan::sim {

namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr int kShift = 3;  // OpenCV fixed-point drawing: 1/8 px
const cv::Scalar kBlack(0, 0, 0), kGrid(228, 228, 228), kWhite(255, 255, 255);

cv::Point Fixed(const cv::Point2d& p) {
  return cv::Point(static_cast<int>(std::lround(p.x * (1 << kShift))), static_cast<int>(std::lround(p.y * (1 << kShift))));
}

std::string TickLabel(double v, double step) {
  const int digits = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", digits, std::abs(v) < 1e-12 * step ? 0.0 : v);
  return buf;
}

void Text(cv::Mat& img, const std::string& s, cv::Point anchor, double scale, int thickness, double align_x,
          double align_y) {
  int base = 0;
  const cv::Size sz = cv::getTextSize(s, kFont, scale, thickness, &base);
  const cv::Point org(anchor.x - static_cast<int>(align_x * sz.width), anchor.y + static_cast<int>(align_y * sz.height));
  cv::putText(img, s, org, kFont, scale, kBlack, thickness, cv::LINE_AA);
}

}  // namespace

std::vector<double> NiceTicks(double lo, double hi, int target) {
  std::vector<double> ticks;
  if (!(hi > lo) || target < 1) return ticks;
  const double raw = (hi - lo) / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * mag;
    if (step >= raw) break;
  }
  for (double t = std::ceil(lo / step - 1e-9) * step; t <= hi + 1e-9 * step; t += step) ticks.push_back(t);
  return ticks;
}

std::vector<double> LogTicks(double lo, double hi) {
  std::vector<double> ticks;
  if (!(lo > 0.0) || !(hi > lo) || !std::isfinite(hi)) return ticks;
  const int k0 = static_cast<int>(std::floor(std::log10(lo))), k1 = static_cast<int>(std::ceil(std::log10(hi)));
  auto inside = [&](double t) { return t >= lo * (1 - 1e-9) && t <= hi * (1 + 1e-9); };
  int decades = 0;
  for (int k = k0; k <= k1; ++k) decades += inside(std::pow(10.0, k));
  const bool fine = decades < 3;
  for (int k = k0; k <= k1; ++k)
    for (double m : {1.0, 2.0, 5.0}) {
      if (m != 1.0 && !fine) continue;
      // 10^k written as a decimal literal so that 0.05 is the double of "0.05", not 5 × 0.01.
      char buf[32];
      std::snprintf(buf, sizeof buf, "%ge%d", m, k);
      const double t = std::strtod(buf, nullptr);
      if (inside(t)) ticks.push_back(t);
    }
  return ticks;
}

PlotCanvas::PlotCanvas(int width, int height, const Axes& axes)
    : image_(height, width, CV_8UC3, kWhite), log_x_(axes.log_x) {
  const int left = 86, right = 24, top = 44, bottom = 62;
  cv::Rect box(left, top, width - left - right, height - top - bottom);
  const double xr = X(axes.x_max) - X(axes.x_min), yr = axes.y_max - axes.y_min;
  sx_ = box.width / xr;
  sy_ = box.height / yr;
  if (axes.equal_aspect) {
    sx_ = sy_ = std::min(sx_, sy_);
    const int w = static_cast<int>(std::lround(xr * sx_)), h = static_cast<int>(std::lround(yr * sy_));
    box = cv::Rect(box.x + (box.width - w) / 2, box.y + (box.height - h) / 2, w, h);
  }
  area_ = box;
  x0_ = X(axes.x_min);
  y0_ = axes.y_min;
  plot_ = image_(area_);
  DrawAxes(axes);
}

cv::Point PlotCanvas::ToPixel(double x, double y) const {
  return cv::Point(area_.x + static_cast<int>(std::lround((X(x) - x0_) * sx_)),
                   area_.y + area_.height - static_cast<int>(std::lround((y - y0_) * sy_)));
}

void PlotCanvas::DrawAxes(const Axes& axes) {
  const double x1 = x0_ + area_.width / sx_, y1 = y0_ + area_.height / sy_;
  // Tick density from the pixel length of each axis: a label about every 90 px.
  const std::vector<double> xt = log_x_ ? LogTicks(std::pow(10.0, x0_), std::pow(10.0, x1))
                                        : NiceTicks(x0_, x1, std::max(2, area_.width / 90));
  const std::vector<double> yt = NiceTicks(y0_, y1, std::max(2, area_.height / 70));
  const double xs = xt.size() > 1 ? xt[1] - xt[0] : 1.0, ys = yt.size() > 1 ? yt[1] - yt[0] : 1.0;
  for (double t : xt) {
    const cv::Point p = ToPixel(t, y0_);
    cv::line(image_, cv::Point(p.x, area_.y), cv::Point(p.x, area_.y + area_.height), kGrid, 1);
    cv::line(image_, p, p + cv::Point(0, 6), kBlack, 1);
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", t);
    Text(image_, log_x_ ? std::string(buf) : TickLabel(t, xs), p + cv::Point(0, 10), 0.5, 1, 0.5, 1.0);
  }
  for (double t : yt) {
    const cv::Point p = ToPixel(x0_, t);
    cv::line(image_, cv::Point(area_.x, p.y), cv::Point(area_.x + area_.width, p.y), kGrid, 1);
    cv::line(image_, p, p - cv::Point(6, 0), kBlack, 1);
    Text(image_, TickLabel(t, ys), p - cv::Point(10, 0), 0.5, 1, 1.0, 0.5);
  }
  cv::rectangle(image_, area_, kBlack, 1);
  Text(image_, axes.title, cv::Point(image_.cols / 2, 14), 0.65, 2, 0.5, 1.0);
  Text(image_, axes.x_label, cv::Point(area_.x + area_.width / 2, area_.y + area_.height + 34), 0.55, 1, 0.5, 1.0);
  if (!axes.y_label.empty()) {
    // OpenCV writes horizontally only: write the label on its own and turn it upwards.
    int base = 0;
    const cv::Size sz = cv::getTextSize(axes.y_label, kFont, 0.55, 1, &base);
    cv::Mat label(sz.height + base + 4, sz.width + 4, CV_8UC3, kWhite);
    cv::putText(label, axes.y_label, cv::Point(2, sz.height + 2), kFont, 0.55, kBlack, 1, cv::LINE_AA);
    cv::rotate(label, label, cv::ROTATE_90_COUNTERCLOCKWISE);
    const int x = 6, y = std::max(0, area_.y + area_.height / 2 - label.rows / 2);
    const cv::Rect dst(x, y, label.cols, std::min(label.rows, image_.rows - y));
    label(cv::Rect(0, 0, dst.width, dst.height)).copyTo(image_(dst));
  }
}

void PlotCanvas::Polyline(const std::vector<core::Vec2>& pts, const cv::Scalar& color, int thickness) {
  for (std::size_t i = 1; i < pts.size(); ++i) {
    if (!pts[i - 1].allFinite() || !pts[i].allFinite()) continue;
    if (log_x_ && !(pts[i - 1].x() > 0.0 && pts[i].x() > 0.0)) continue;
    const cv::Point2d a((X(pts[i - 1].x()) - x0_) * sx_, area_.height - (pts[i - 1].y() - y0_) * sy_);
    const cv::Point2d b((X(pts[i].x()) - x0_) * sx_, area_.height - (pts[i].y() - y0_) * sy_);
    cv::line(plot_, Fixed(a), Fixed(b), color, thickness, cv::LINE_AA, kShift);
  }
}

void PlotCanvas::Dots(const std::vector<core::Vec2>& pts, const cv::Scalar& color, int radius_px) {
  for (const core::Vec2& p : pts) {
    if (!p.allFinite() || (log_x_ && !(p.x() > 0.0))) continue;
    const cv::Point q = ToPixel(p.x(), p.y()) - area_.tl();
    if (q.x < 0 || q.y < 0 || q.x >= area_.width || q.y >= area_.height) continue;
    if (radius_px <= 0) plot_.at<cv::Vec3b>(q) = cv::Vec3b(static_cast<uchar>(color[0]), static_cast<uchar>(color[1]),
                                                           static_cast<uchar>(color[2]));
    else cv::circle(plot_, q, radius_px, color, cv::FILLED, cv::LINE_AA);
  }
}

void PlotCanvas::Disc(const core::Vec2& c, double r, const cv::Scalar& color) {
  const cv::Point2d p((X(c.x()) - x0_) * sx_, area_.height - (c.y() - y0_) * sy_);
  cv::circle(plot_, Fixed(p), static_cast<int>(std::lround(r * sx_ * (1 << kShift))), color, cv::FILLED, cv::LINE_AA,
             kShift);
}

void PlotCanvas::Box(const core::Vec2& lo, const core::Vec2& hi, const cv::Scalar& color) {
  cv::rectangle(plot_, ToPixel(lo.x(), hi.y()) - area_.tl(), ToPixel(hi.x(), lo.y()) - area_.tl(), color, cv::FILLED);
}

void PlotCanvas::Segment(const core::Vec2& a, const core::Vec2& b, const cv::Scalar& color, int thickness) {
  cv::line(plot_, ToPixel(a.x(), a.y()) - area_.tl(), ToPixel(b.x(), b.y()) - area_.tl(), color, thickness, cv::LINE_AA);
}

void PlotCanvas::Marker(const core::Vec2& p, const cv::Scalar& color, int type, int size) {
  cv::drawMarker(plot_, ToPixel(p.x(), p.y()) - area_.tl(), color, type, size, 2, cv::LINE_AA);
}

void PlotCanvas::Legend(const std::vector<std::pair<std::string, cv::Scalar>>& entries) {
  if (entries.empty()) return;
  int width = 0, base = 0;
  for (const auto& e : entries) width = std::max(width, cv::getTextSize(e.first, kFont, 0.5, 1, &base).width);
  const int row = 20, w = width + 50, h = row * static_cast<int>(entries.size()) + 10;
  const cv::Rect box(area_.x + area_.width - w - 8, area_.y + 8, w, h);
  cv::rectangle(image_, box, kWhite, cv::FILLED);
  cv::rectangle(image_, box, cv::Scalar(160, 160, 160), 1);
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const int y = box.y + 15 + row * static_cast<int>(i);
    cv::line(image_, cv::Point(box.x + 8, y), cv::Point(box.x + 34, y), entries[i].second, 3, cv::LINE_AA);
    Text(image_, entries[i].first, cv::Point(box.x + 42, y), 0.5, 1, 0.0, 0.5);
  }
}

namespace {

// cv::imwrite with its failures (false, or an exception) as a Status.
core::Status WriteImage(const std::string& path, const cv::Mat& image) {
  bool ok = false;
  try {
    ok = cv::imwrite(path, image);
  } catch (const cv::Exception& e) {
    return core::Status::Internal("plot: cannot write " + path + ": " + e.what());
  }
  return ok ? core::Status::Ok() : core::Status::Internal("plot: cannot write " + path);
}

}  // namespace

core::Status PlotCanvas::Write(const std::string& path) const { return WriteImage(path, image_); }

namespace {

std::vector<std::pair<std::string, cv::Scalar>> LegendOf(const std::vector<Series>& series) {
  std::vector<std::pair<std::string, cv::Scalar>> out;
  for (const Series& s : series) {
    if (s.label.empty()) continue;
    bool seen = false;
    for (const auto& e : out) seen = seen || e.first == s.label;
    if (!seen) out.emplace_back(s.label, s.color);
  }
  return out;
}

std::vector<core::Vec2> Points(const Series& s) {
  std::vector<core::Vec2> p;
  for (std::size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) p.emplace_back(s.x[i], s.y[i]);
  return p;
}

}  // namespace

namespace {

// The panel drawn on a fresh canvas, axes fitted to the finite data (positive x on a log axis).
PlotCanvas DrawPanel(const LinePanel& panel, int width, int height) {
  double x_lo = std::numeric_limits<double>::infinity(), x_hi = -x_lo, y_lo = x_lo, y_hi = -x_lo;
  for (const Series& s : panel.series)
    for (std::size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i]) || (panel.log_x && !(s.x[i] > 0.0))) continue;
      x_lo = std::min(x_lo, s.x[i]);
      x_hi = std::max(x_hi, s.x[i]);
      y_lo = std::min(y_lo, s.y[i]);
      y_hi = std::max(y_hi, s.y[i]);
    }
  if (!std::isfinite(x_lo)) x_lo = panel.log_x ? 1.0 : 0.0, x_hi = panel.log_x ? 10.0 : 1.0, y_lo = 0.0, y_hi = 1.0;
  if (y_lo >= 0.0) y_lo = 0.0;
  if (panel.log_x) {
    // A margin of a tenth of the range on each side, so that the end points are not on the frame.
    if (!(x_hi > x_lo)) x_lo /= 10.0, x_hi *= 10.0;
    const double margin = std::pow(x_hi / x_lo, 0.1);
    x_lo /= margin;
    x_hi *= margin;
  } else if (!(x_hi > x_lo)) {
    x_hi = x_lo + 1.0;
  }
  if (!(y_hi > y_lo)) y_hi = y_lo + 1.0;
  Axes axes;
  axes.x_min = x_lo;
  axes.x_max = x_hi;
  axes.y_min = y_lo;
  // Markers mean a few points that may sit anywhere, so leave the legend a band of its own.
  axes.y_max = y_hi + (panel.markers ? 0.3 : 0.08) * (y_hi - y_lo);
  axes.title = panel.title;
  axes.x_label = panel.x_label;
  axes.y_label = panel.y_label;
  axes.log_x = panel.log_x;
  PlotCanvas c(width, height, axes);
  for (const Series& s : panel.series) {
    std::vector<core::Vec2> p = Points(s);
    if (panel.log_x)
      for (core::Vec2& q : p)
        if (!(q.x() > 0.0)) q.x() = std::numeric_limits<double>::quiet_NaN();  // breaks the line
    c.Polyline(p, s.color, 2);
    if (panel.markers) c.Dots(p, s.color, 5);
  }
  c.Legend(LegendOf(panel.series));
  return c;
}

}  // namespace

core::Status PlotTimeSeries(const std::string& path, const std::string& title, const std::string& x_label,
                            const std::string& y_label, const std::vector<Series>& series) {
  return DrawPanel(LinePanel{title, x_label, y_label, series, false, false}, 960, 520).Write(path);
}

core::Status PlotPanels(const std::string& path, const std::vector<LinePanel>& panels) {
  if (panels.empty()) return core::Status::InvalidArgument("plot: no panels for " + path);
  std::vector<cv::Mat> images;
  for (const LinePanel& p : panels) images.push_back(DrawPanel(p, 960, 520).image());
  cv::Mat all;
  cv::vconcat(images, all);
  return WriteImage(path, all);
}

core::Status PlotTopDown(const std::string& path, const World& world, const std::string& title,
                         const std::vector<Series>& paths) {
  Axes axes;
  axes.x_min = world.plot_min.x();
  axes.x_max = world.plot_max.x();
  axes.y_min = world.plot_min.y();
  axes.y_max = world.plot_max.y();
  axes.title = title;
  axes.x_label = "x [m]";
  axes.y_label = "y [m]";
  axes.equal_aspect = true;
  const double aspect = (axes.y_max - axes.y_min) / (axes.x_max - axes.x_min);
  const int width = 1100;
  const int height = std::clamp(static_cast<int>(106 + (width - 110) * aspect), 420, 1100);
  PlotCanvas c(width, height, axes);
  std::vector<core::Vec2> landmarks;
  for (const Landmark& l : world.landmarks()) {
    const core::Vec2 p = l.position.head<2>();
    if ((p.array() >= world.plot_min.array()).all() && (p.array() <= world.plot_max.array()).all()) landmarks.push_back(p);
  }
  // Sparse landmarks as visible dots, dense ones as single pixels (so that density shows).
  c.Dots(landmarks, cv::Scalar(215, 160, 90), landmarks.size() < 3000 ? 1 : 0);
  const cv::Scalar obstacle(140, 140, 140);
  for (const Primitive& p : world.primitives()) {
    if (!p.obstacle) continue;
    switch (p.kind) {
      case PrimitiveKind::kBox:
        c.Box((p.box.center - p.box.half).head<2>(), (p.box.center + p.box.half).head<2>(), obstacle);
        break;
      case PrimitiveKind::kCylinder: c.Disc(p.cylinder.base.head<2>(), p.cylinder.radius, obstacle); break;
      case PrimitiveKind::kPlane: {
        // A wall: its horizontal extent.
        const Vec3 h = std::abs(p.plane.u.z()) < std::abs(p.plane.v.z()) ? p.plane.u : p.plane.v;
        c.Segment((p.plane.center - h).head<2>(), (p.plane.center + h).head<2>(), cv::Scalar(90, 90, 90), 4);
        break;
      }
    }
  }
  for (const Series& s : paths) c.Polyline(Points(s), s.color, 2);
  c.Marker(world.start.head<2>(), kBlack, cv::MARKER_SQUARE, 12);
  c.Marker(world.goal.head<2>(), cv::Scalar(0, 140, 0), cv::MARKER_STAR, 18);
  std::vector<std::pair<std::string, cv::Scalar>> legend = LegendOf(paths);
  legend.emplace_back("obstacle", obstacle);
  legend.emplace_back("landmark", cv::Scalar(215, 160, 90));
  c.Legend(legend);
  return c.Write(path);
}

}  // namespace paplan::sim
