// Internal interface of the CUDA backend (perception_cuda.cu), kept free of Eigen and of CUDA
// headers so that both g++ and nvcc compile it. Only built with PAPLAN_HAVE_CUDA.
#pragma once

#include <memory>
#include <string>

#include "paplan/kernels/perception_kernels.h"

namespace paplan::kernels::cuda {

// True when a CUDA device can run the kernels; otherwise *why says what is missing.
bool DeviceAvailable(std::string* why);

// Device buffers for one engine: the features (uploaded once per scene) and the per-batch
// pose table and results (grown as needed).
class Context {
 public:
  // nullptr (and *error) when no device or out of memory.
  static std::unique_ptr<Context> Create(std::string* error);
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  const std::string& device_name() const { return device_name_; }

  // Features as float SoA (perception_kernels.h FeatureTable, relative to the origin).
  bool UploadFeatures(const FeatureTable& features, std::string* error);

  // For each of num_poses rows of the host pose table: the visible count and, through
  // PositionStdFromInformation on the device, pos_std (3 per pose, m) and ok (1 = not
  // degenerate). scale = σ_n⁻².
  bool EvaluatePoses(const KernelCamera& camera, const PoseTable& poses, int num_poses, double scale,
                     int min_visible, double* pos_std, int* visible, unsigned char* ok, std::string* error);

 private:
  Context() = default;
  struct Buffers;
  std::unique_ptr<Buffers> b_;
  std::string device_name_;
};

}  // namespace paplan::kernels::cuda
