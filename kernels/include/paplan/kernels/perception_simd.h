// The `simd` backend's kernels (Google Highway, dynamic dispatch): the batch sampler and the
// float32 information kernels of perception_kernels.h (SPEC §6, §8).
//
// The best target the CPU supports (AVX-512, AVX2+FMA, SSE4, or portable scalar code) is chosen
// once, by SelectSimdKernels(); a PerceptionEngine stores the returned table and never
// dispatches per call. Every kernel allocates nothing, throws nothing and writes only the output
// ranges it is given. They are not declared noexcept only because Highway 1.0.3's HWY_EXPORT
// tables cannot hold pointers to noexcept functions.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <hwy/aligned_allocator.h>

#include "paplan/core/camera.h"
#include "paplan/core/candidate_batch.h"
#include "paplan/kernels/perception_kernels.h"

namespace paplan::kernels {

// What sampling needs besides the batch: the camera mount and the shifted origin O.
struct SamplingParams {
  double R_BC[9];    // row-major, camera → body
  double t_BC[3];    // m, in B
  double origin[3];  // O, m, in W
};

// Samples lanes[i] of the batch at t_j = jT/N, j = 1..N, N = first_pose[i+1] − first_pose[i]
// (SPEC §6; the caller computes N with PerceptionSampleCount), with the yaw of the batch's yaw
// columns (SPEC §3: the lane's mode, parameters and holds, core/yaw_policy.h), and writes rows
// first_pose[i] + j − 1 of `poses` and of t_out. Both must have room for kFeaturePad rows past
// the last one (full-width stores).
using SamplePosesFn = void (*)(const core::CandidateBatch& batch, const int* lanes, const int* first_pose,
                               int num_lanes, const SamplingParams& params, const PoseTable& poses,
                               double* t_out);

// Accumulates the 21 upper entries of σ_n² Λ_j (perception_kernels.h) for poses
// [first, first + count) into info_out[e · info_stride + (p − first)] (structure of arrays,
// info_stride ≥ count + kFeaturePad), and the visible count into visible_out[p − first].
// scratch must hold 3 (features.count + 2 kFeaturePad) floats, 64-byte aligned.
using InformationFn = void (*)(const KernelCamera& camera, const FeatureTable& features, const PoseTable& poses,
                               int first, int count, float* scratch, double* info_out, std::size_t info_stride,
                               int* visible_out);

// PositionStdFromInformation (pose_covariance.h) for `count` poses at once, lanes = poses:
// reads info (as InformationFn writes it), scale = σ_n⁻², and writes pos_std[3 q + i] and
// ok[q] = 1 when the pose has ≥ min_visible visible features and a positive definite Λ.
using FinishFn = void (*)(const double* info, std::size_t info_stride, const int* visible, int count, double scale,
                          int min_visible, double* pos_std, unsigned char* ok);

struct SimdKernels {
  SamplePosesFn sample_poses = nullptr;
  // Lanes = features, the visible ones compacted first (docs/kernels.md, "Vectorisation axis").
  InformationFn information = nullptr;
  FinishFn finish = nullptr;
  const char* target = "";  // Highway's name of the chosen target, e.g. "AVX3"
  int float_lanes = 0;      // float32 lanes per vector on that target
};

// The kernels of the best target this CPU supports (hwy::SupportedTargets()).
SimdKernels SelectSimdKernels();

// The kernels' float32 camera (t_exp²/12 and σ_n² precomputed) and the sampler's mount and origin.
KernelCamera MakeKernelCamera(const core::Camera& camera);
SamplingParams MakeSamplingParams(const core::Camera& camera, const core::Vec3& origin);

// Features as the kernels' FeatureTable: float32 SoA relative to an origin, each column padded
// with zeros to a multiple of kFeaturePad and 64-byte aligned. Owns its storage.
class FeatureBuffer {
 public:
  void Assign(const std::vector<core::Vec3>& features, const core::Vec3& origin);
  FeatureTable table() const;

 private:
  hwy::AlignedFreeUniquePtr<float[]> data_;
  std::size_t stride_ = 0;
  int count_ = 0;
};

}  // namespace paplan::kernels
