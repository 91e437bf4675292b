// FRAME.json (frame.h): the JSON parser with its duplicate-key and range checks, and the frame
// reader up to and including its depth image (a valid 16-bit PNG written once, depth.png).
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "fuzz_common.h"
#include "paplan/core/frame.h"
#include "paplan/core/json_text.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  cv::Mat m(120, 160, CV_16UC1, cv::Scalar(4000));
  for (int v = 0; v < 120; ++v)
    for (int u = 0; u < 8; ++u) m.at<std::uint16_t>(v, u) = 0;  // some invalid pixels
  cv::imwrite((paplan::fuzz::ScratchDir() / "depth.png").string(), m);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace paplan::core;
  auto doc = ParseJsonText(paplan::fuzz::Text(data, size), "fuzz");
  if (!doc.ok()) return 0;
  auto frame = ParseFrame(doc.value(), paplan::fuzz::ScratchDir().string());
  if (frame.ok() && (frame->depth.width() != frame->camera.width || frame->depth.height() != frame->camera.height))
    std::abort();
  return 0;
}
