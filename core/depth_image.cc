#include "paplan/core/depth_image.h"

#include <cmath>
#include <filesystem>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace paplan::core {

const char* ToString(InvalidDepthPolicy p) {
  switch (p) {
    case InvalidDepthPolicy::kOccupied: return "occupied";
    case InvalidDepthPolicy::kMaxRange: return "max_range";
    case InvalidDepthPolicy::kFree: return "free";
  }
  return "?";
}

bool ParseInvalidDepthPolicy(const std::string& s, InvalidDepthPolicy* out) {
  for (auto p : {InvalidDepthPolicy::kOccupied, InvalidDepthPolicy::kMaxRange, InvalidDepthPolicy::kFree}) {
    if (s == ToString(p)) {
      *out = p;
      return true;
    }
  }
  return false;
}

DepthImage DepthImage::FromMetres(int width, int height, const std::vector<float>& raw,
                                  const DepthPolicy& policy) {
  DepthImage img;
  img.width_ = width;
  img.height_ = height;
  img.policy_ = policy;
  img.depth_.resize(raw.size());
  img.valid_.resize(raw.size());
  float fill = std::numeric_limits<float>::infinity();
  if (policy.invalid == InvalidDepthPolicy::kOccupied) fill = static_cast<float>(policy.invalid_depth_m);
  if (policy.invalid == InvalidDepthPolicy::kMaxRange) fill = static_cast<float>(policy.max_range_m);
  for (std::size_t i = 0; i < raw.size(); ++i) {
    const bool ok = std::isfinite(raw[i]) && raw[i] > 0.0f;
    img.valid_[i] = ok ? 1 : 0;
    img.depth_[i] = ok ? raw[i] : fill;
    img.invalid_count_ += ok ? 0 : 1;
  }
  return img;
}

Expected<DepthImage> DepthImage::FromMat(const cv::Mat& mat, double scale_m, const DepthPolicy& policy) {
  if (mat.empty()) return Status::InvalidArgument("depth: the image is empty");
  if (mat.channels() != 1 || (mat.depth() != CV_16U && mat.depth() != CV_32F))
    return Status::InvalidArgument("depth: pixel type must be 16UC1 (scaled by depth.scale_m) or 32FC1 (metres), got " +
                                   cv::typeToString(mat.type()));
  if (!(std::isfinite(scale_m) && scale_m > 0.0))
    return Status::InvalidArgument("depth.scale_m: must be a finite number > 0");
  std::vector<float> raw(static_cast<std::size_t>(mat.rows) * mat.cols);
  for (int v = 0; v < mat.rows; ++v) {
    for (int u = 0; u < mat.cols; ++u) {
      float d;
      if (mat.depth() == CV_16U) {
        const auto x = mat.at<std::uint16_t>(v, u);
        d = (x == 0 || x == 65535) ? 0.0f : static_cast<float>(x * scale_m);
      } else {
        d = mat.at<float>(v, u);  // 32FC1 is metres whatever scale_m says
      }
      raw[static_cast<std::size_t>(v) * mat.cols + u] = d;
    }
  }
  return FromMetres(mat.cols, mat.rows, raw, policy);
}

Expected<DepthImage> DepthImage::Load(const std::string& path, double scale_m, const DepthPolicy& policy) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    return Status::NotFound("depth.path: no such file: " + path);
  cv::Mat mat = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (mat.empty()) return Status::InvalidArgument("depth.path: cannot decode image: " + path);
  return FromMat(mat, scale_m, policy);
}

}  // namespace paplan::core
