// The depth image reader (depth_image.h) on arbitrary files: the PNG header check, libpng's
// decoding with its errors as Status, and OpenCV for anything that is not a PNG.
#include <cstdio>

#include "fuzz_common.h"
#include "paplan/core/depth_image.h"
#include "paplan/core/limits.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace paplan::core;
  const std::string path = (paplan::fuzz::ScratchDir() / "input.img").string();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) return 0;
  std::fwrite(data, 1, size, f);
  std::fclose(f);
  auto img = DepthImage::Load(path, 1e-3, DepthPolicy{});
  if (img.ok() && (img->width() < 1 || img->width() > limits::kMaxImageWidth || img->height() < 1 ||
                   img->height() > limits::kMaxImageHeight))
    std::abort();
  return 0;
}
