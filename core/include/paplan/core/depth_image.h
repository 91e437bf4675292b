// A depth image in metres, with the invalid-pixel policy of SPEC §5 applied.
//
// Input is 16UC1 in millimetres (or any integer unit, via scale_m) or 32FC1 in metres. A pixel
// is invalid when it is 0, NaN, non-finite, negative, deeper than limits::kMaxDepth (1 km), or
// 65535 in a 16-bit image. Invalid pixels take the depth their policy gives:
//   occupied (default): an obstacle at invalid_depth_m (0.5 m), the conservative choice;
//   max_range:          an obstacle at max_range_m (20 m), for sky and long range;
//   free:               +infinity, RAPPIDS's unsafe behaviour, kept for comparison only.
// Storage is row-major float, pixel (u, v) at data()[v * width + u], with u the column.
#pragma once

#include <string>
#include <vector>

#include "paplan/core/status.h"

namespace cv {
class Mat;
}

namespace paplan::core {

enum class InvalidDepthPolicy { kOccupied, kMaxRange, kFree };

struct DepthPolicy {
  InvalidDepthPolicy invalid = InvalidDepthPolicy::kOccupied;
  double invalid_depth_m = 0.5;
  double max_range_m = 20.0;
};

// "occupied", "max_range" or "free".
const char* ToString(InvalidDepthPolicy p);
bool ParseInvalidDepthPolicy(const std::string& s, InvalidDepthPolicy* out);

class DepthImage {
 public:
  DepthImage() = default;

  // Reads a 16-bit greyscale PNG (header first: its size and pixel type are checked against
  // expected_width × expected_height, when > 0, and limits.h before anything is decoded; libpng's
  // messages become the error), or another format (TIFF for 32FC1) through
  // cv::imread(IMREAD_UNCHANGED), its file size bounded first (limits::kMaxDepthFileBytes). A
  // missing file, an empty or undecodable image, a size mismatch or a pixel type other than
  // 16UC1/32FC1 is an error. Pixels deeper than limits::kMaxDepth count as invalid.
  static Expected<DepthImage> Load(const std::string& path, double scale_m, const DepthPolicy& policy,
                                   int expected_width = 0, int expected_height = 0);
  static Expected<DepthImage> FromMat(const cv::Mat& mat, double scale_m, const DepthPolicy& policy);
  // From raw depths in metres (invalid: 0 or non-finite).
  static DepthImage FromMetres(int width, int height, const std::vector<float>& raw,
                               const DepthPolicy& policy);

  int width() const { return width_; }
  int height() const { return height_; }
  bool empty() const { return depth_.empty(); }
  // Depth in metres after the policy; +infinity for free invalid pixels.
  float at(int u, int v) const { return depth_[static_cast<std::size_t>(v) * width_ + u]; }
  bool valid(int u, int v) const { return valid_[static_cast<std::size_t>(v) * width_ + u] != 0; }
  const float* data() const { return depth_.data(); }
  int invalid_count() const { return invalid_count_; }
  const DepthPolicy& policy() const { return policy_; }
  // The fraction of valid pixels (1 for an empty image).
  double valid_fraction() const;
  // The same image with its invalid pixels under another policy (the valid ones unchanged).
  DepthImage WithPolicy(const DepthPolicy& policy) const;

 private:
  int width_ = 0, height_ = 0;
  std::vector<float> depth_;
  std::vector<unsigned char> valid_;
  int invalid_count_ = 0;
  DepthPolicy policy_;
};

}  // namespace paplan::core
