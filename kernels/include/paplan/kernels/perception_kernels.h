// The float32 perception-kernel contract shared by the SIMD (Highway) and CUDA backends
// (SPEC §6, §8). It is plain C++ with no Eigen, so that nvcc can include it.
//
// Pipeline per batch: (1) sampling turns each candidate into N poses (SPEC §2–3) and writes
// one PoseTable row per pose; (2) the information kernel accumulates, per pose, the 21 upper
// entries of Λ_j = Σ_k Jᵀ Σ_b⁻¹ J over the visible features, in float32; (3) the finish
// (pose_covariance.h, float64) turns Λ_j into pos_std and the degenerate flag.
//
// Frames and the shifted origin: feature positions and camera centres are stored relative to
// an origin O (the first candidate's start), in float, so that float32 keeps millimetres even
// far from the world origin. P' = R_CW (P − t_WC) = R_CW (P − O) − o with o = R_CW (t_WC − O).
//
// Per-feature algebra (x̄ = X'/Z', ȳ = Y'/Z', ι = 1/Z'; rows of J, paper eq. jacobian_expanded):
//   j1 = fx [ι, 0, −x̄ι, −x̄ȳ, 1 + x̄², −ȳ],   j2 = fy [0, ι, −ȳι, −(1 + ȳ²), x̄ȳ, x̄]
//   Ṗ' = −(w × P' + k), with w = R_CB ω (ω in C) and k = w × R_CB t_BC + R_CW v, so the image
//   velocity is ḃ = −J [k; w]: u̇ = −j1·m, v̇ = −j2·m with m = [k; w] (per pose).
//   Σ_b⁻¹ = σ_n⁻² (I − c ḃḃᵀ), c = a/(σ_n² + a|ḃ|²), a = t_exp²/12 (Sherman–Morrison), hence
//   Jᵀ Σ_b⁻¹ J = σ_n⁻² (j1 j1ᵀ + j2 j2ᵀ − c g gᵀ) with g = Jᵀḃ = u̇ j1 + v̇ j2.
// The kernels accumulate the bracket (51 FMAs, using the zeros of j1 and j2) and the finish
// multiplies by σ_n⁻² in float64.
#pragma once

#include <cstddef>
#include <cstdint>

// Host and device functions when nvcc compiles them.
#if defined(__CUDACC__)
#define PAPLAN_HD __host__ __device__
#else
#define PAPLAN_HD
#endif

namespace paplan::kernels {

// Camera and perception settings in the kernels' float32 form.
struct KernelCamera {
  float fx, fy, cx, cy;  // px
  float width, height;   // px; visible when 0 ≤ u < width and 0 ≤ v < height
  float z_min, z_max;    // m; visible when z_min < Z' < z_max
  float blur_a;          // t_exp²/12, s²
  float sigma2;          // σ_n², px²
};

// Fields of a PoseTable row; R_CW is row-major.
enum PoseField : int {
  kPoseR00 = 0, kPoseR01, kPoseR02, kPoseR10, kPoseR11, kPoseR12, kPoseR20, kPoseR21, kPoseR22,
  kPoseO0, kPoseO1, kPoseO2,  // o = R_CW (t_WC − O), m
  kPoseK0, kPoseK1, kPoseK2,  // k = w × R_CB t_BC + R_CW v, m/s
  kPoseW0, kPoseW1, kPoseW2,  // w = R_CB ω, rad/s
  kPoseFields,
};

// Structure of arrays over poses: field f of pose p is data[f * stride + p].
struct PoseTable {
  float* data = nullptr;
  std::size_t stride = 0;
  float* field(int f) const { return data + static_cast<std::size_t>(f) * stride; }
};

// The 21 upper-triangular entries of a symmetric 6×6 matrix, row-major: (0,0), (0,1), …,
// (0,5), (1,1), …, (5,5). ξ = [translation; rotation] as in SPEC §6.
inline constexpr int kInfoEntries = 21;
PAPLAN_HD constexpr int InfoIndex(int a, int b) {  // requires a <= b
  return a * 6 - a * (a - 1) / 2 + (b - a);
}

// Features as float SoA relative to the origin O, each column padded with zeros to a multiple
// of kFeaturePad so that full-width loads stay in bounds.
inline constexpr int kFeaturePad = 16;
struct FeatureTable {
  const float* x = nullptr;
  const float* y = nullptr;
  const float* z = nullptr;
  int count = 0;
};

}  // namespace paplan::kernels
