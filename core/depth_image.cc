#include "paplan/core/depth_image.h"

#include <png.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "paplan/core/limits.h"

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

namespace {
// The depth an invalid pixel takes under the policy (SPEC §5).
float InvalidFill(const DepthPolicy& policy) {
  if (policy.invalid == InvalidDepthPolicy::kOccupied) return static_cast<float>(policy.invalid_depth_m);
  if (policy.invalid == InvalidDepthPolicy::kMaxRange) return static_cast<float>(policy.max_range_m);
  return std::numeric_limits<float>::infinity();
}
}  // namespace

DepthImage DepthImage::FromMetres(int width, int height, const std::vector<float>& raw,
                                  const DepthPolicy& policy) {
  DepthImage img;
  img.width_ = width;
  img.height_ = height;
  img.policy_ = policy;
  img.depth_.resize(raw.size());
  img.valid_.resize(raw.size());
  const float fill = InvalidFill(policy);
  for (std::size_t i = 0; i < raw.size(); ++i) {
    const bool ok = std::isfinite(raw[i]) && raw[i] > 0.0f && raw[i] <= static_cast<float>(limits::kMaxDepth);
    img.valid_[i] = ok ? 1 : 0;
    img.depth_[i] = ok ? raw[i] : fill;
    img.invalid_count_ += ok ? 0 : 1;
  }
  return img;
}

double DepthImage::valid_fraction() const {
  return depth_.empty() ? 1.0 : 1.0 - static_cast<double>(invalid_count_) / static_cast<double>(depth_.size());
}

DepthImage DepthImage::WithPolicy(const DepthPolicy& policy) const {
  DepthImage img = *this;
  img.policy_ = policy;
  const float fill = InvalidFill(policy);
  for (std::size_t i = 0; i < img.depth_.size(); ++i)
    if (!img.valid_[i]) img.depth_[i] = fill;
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

namespace {

// The IHDR chunk of a PNG file: its first 24 bytes (signature, chunk length and type, width,
// height), then bit depth and colour type. false when the file does not start as a PNG.
struct PngHeader {
  std::uint32_t width = 0, height = 0;
  int bit_depth = 0, color_type = 0;
};

bool ReadPngHeader(const std::string& path, PngHeader* h) {
  static constexpr unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  unsigned char b[26];
  std::ifstream in(path, std::ios::binary);
  if (!in.read(reinterpret_cast<char*>(b), sizeof b)) return false;
  if (std::memcmp(b, kSignature, 8) != 0 || std::memcmp(b + 12, "IHDR", 4) != 0) return false;
  auto be32 = [&](int at) {
    return (std::uint32_t{b[at]} << 24) | (std::uint32_t{b[at + 1]} << 16) | (std::uint32_t{b[at + 2]} << 8) |
           std::uint32_t{b[at + 3]};
  };
  h->width = be32(16);
  h->height = be32(20);
  h->bit_depth = b[24];
  h->color_type = b[25];
  return true;
}

// libpng reports through these instead of its own stderr lines; the error unwinds to setjmp.
struct PngErrors {
  std::string message;
};
void PngError(png_structp png, png_const_charp msg) {
  static_cast<PngErrors*>(png_get_error_ptr(png))->message = msg;
  png_longjmp(png, 1);
}
void PngWarning(png_structp, png_const_charp) {}

// The libpng calls under setjmp, in a frame that holds no C++ object (longjmp skips no
// destructor and clobbers nothing): false when libpng reported an error.
bool ReadPngRows(png_structp png, png_infop info, std::FILE* file, png_bytepp rows, png_uint_32 width,
                 png_uint_32 height) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_init_io(png, file);
  png_set_user_limits(png, static_cast<png_uint_32>(limits::kMaxImageWidth),
                      static_cast<png_uint_32>(limits::kMaxImageHeight));
  png_read_info(png, info);
  if (png_get_image_width(png, info) != width || png_get_image_height(png, info) != height ||
      png_get_bit_depth(png, info) != 16 || png_get_color_type(png, info) != PNG_COLOR_TYPE_GRAY)
    png_error(png, "the header changed while reading");
  png_set_swap(png);  // PNG stores 16-bit samples big-endian
  png_read_update_info(png, info);
  png_read_image(png, rows);
  png_read_end(png, nullptr);
  return true;
}

// Decodes a 16-bit greyscale PNG whose header was checked into a 16UC1 Mat (already sized).
bool DecodePng16(std::FILE* file, cv::Mat* mat, std::string* error) {
  PngErrors errors;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &errors, PngError, PngWarning);
  if (png == nullptr) {
    *error = "cannot start the PNG decoder";
    return false;
  }
  png_infop info = png_create_info_struct(png);
  std::vector<png_bytep> rows(static_cast<std::size_t>(mat->rows));
  for (int v = 0; v < mat->rows; ++v) rows[static_cast<std::size_t>(v)] = mat->ptr<png_byte>(v);
  const bool ok = info != nullptr && ReadPngRows(png, info, file, rows.data(), static_cast<png_uint_32>(mat->cols),
                                                 static_cast<png_uint_32>(mat->rows));
  png_destroy_read_struct(&png, info != nullptr ? &info : nullptr, nullptr);
  if (!ok) *error = errors.message.empty() ? "cannot decode the PNG" : errors.message;
  return ok;
}

std::string PngTypeName(int bit_depth, int color_type) {
  const char* kind = color_type == PNG_COLOR_TYPE_GRAY         ? "greyscale"
                     : color_type == PNG_COLOR_TYPE_GRAY_ALPHA ? "greyscale+alpha"
                     : color_type == PNG_COLOR_TYPE_PALETTE    ? "palette"
                     : color_type == PNG_COLOR_TYPE_RGB        ? "RGB"
                     : color_type == PNG_COLOR_TYPE_RGB_ALPHA  ? "RGBA"
                                                               : "unknown colour type";
  return std::to_string(bit_depth) + "-bit " + kind;
}

// The size checks of Load, on the header's size, before anything is decoded.
Status CheckSize(long long width, long long height, int expected_width, int expected_height, const std::string& path) {
  if (expected_width > 0 && width != expected_width)
    return Status::InvalidArgument("camera.width: " + std::to_string(expected_width) +
                                   " does not match the depth image width " + std::to_string(width) + " (" + path + ")");
  if (expected_height > 0 && height != expected_height)
    return Status::InvalidArgument("camera.height: " + std::to_string(expected_height) +
                                   " does not match the depth image height " + std::to_string(height) + " (" + path +
                                   ")");
  if (width < 1 || height < 1 || width > limits::kMaxImageWidth || height > limits::kMaxImageHeight)
    return Status::InvalidArgument("depth.path: the image is " + std::to_string(width) + " x " +
                                   std::to_string(height) + " px, outside the limit of 1 x 1 to " +
                                   std::to_string(limits::kMaxImageWidth) + " x " +
                                   std::to_string(limits::kMaxImageHeight) + " (" + path + ")");
  return Status::Ok();
}

}  // namespace

Expected<DepthImage> DepthImage::Load(const std::string& path, double scale_m, const DepthPolicy& policy,
                                      int expected_width, int expected_height) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    return Status::NotFound("depth.path: no such file: " + path);
  if (!(std::isfinite(scale_m) && scale_m > 0.0))
    return Status::InvalidArgument("depth.scale_m: must be a finite number > 0");
  PngHeader h;
  if (ReadPngHeader(path, &h)) {
    if (Status s = CheckSize(h.width, h.height, expected_width, expected_height, path); !s.ok()) return s;
    if (h.bit_depth != 16 || h.color_type != PNG_COLOR_TYPE_GRAY)
      return Status::InvalidArgument("depth: pixel type must be 16UC1 (scaled by depth.scale_m) or 32FC1 (metres), got a " +
                                     PngTypeName(h.bit_depth, h.color_type) + " PNG (" + path + ")");
    cv::Mat mat(static_cast<int>(h.height), static_cast<int>(h.width), CV_16UC1);
    std::FILE* file = std::fopen(path.c_str(), "rb");
    if (file == nullptr) return Status::NotFound("depth.path: cannot open " + path);
    std::string error;
    const bool ok = DecodePng16(file, &mat, &error);
    std::fclose(file);
    if (!ok) return Status::InvalidArgument("depth.path: cannot decode image: " + error + " (" + path + ")");
    return FromMat(mat, scale_m, policy);
  }
  // Other formats (TIFF for 32FC1) have no header read here: their file size is bounded before
  // OpenCV decodes them, and their size checked after.
  const std::uintmax_t bytes = std::filesystem::file_size(path, ec);
  if (!ec && bytes > limits::kMaxDepthFileBytes)
    return Status::InvalidArgument("depth.path: " + std::to_string(bytes) + " bytes, more than the limit of " +
                                   std::to_string(limits::kMaxDepthFileBytes) + " for a non-PNG image (" + path + ")");
  cv::Mat mat;
  try {
    mat = cv::imread(path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
    mat.release();
  }
  if (mat.empty()) return Status::InvalidArgument("depth.path: cannot decode image: " + path);
  if (Status s = CheckSize(mat.cols, mat.rows, expected_width, expected_height, path); !s.ok()) return s;
  return FromMat(mat, scale_m, policy);
}

}  // namespace paplan::core
