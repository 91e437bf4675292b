// The `cuda` backend's device code: the information kernel and the float64 finish of
// perception_kernels.h / pose_covariance.h, one thread block per pose (SPEC §6, §8).
//
// Layout: block p handles pose p; its threads stride over the features (lanes = features, as the
// SIMD kernel: docs/kernels.md), each accumulating the 21 entries of its features in float32
// registers. A warp-shuffle then shared-memory reduction sums them in float64, and thread 0
// runs PositionStdFromInformation. Invisible features cost only the projection.
#include <cuda_runtime.h>

#include <string>

#include "paplan/kernels/pose_covariance.h"
#include "perception_cuda.h"

namespace paplan::kernels::cuda {

namespace {

constexpr int kThreads = 128;
constexpr int kWarps = kThreads / 32;

std::string Error(const char* what, cudaError_t e) { return std::string(what) + ": " + cudaGetErrorString(e); }

// The bracket j1 j1ᵀ + j2 j2ᵀ − c g gᵀ of one feature (perception_kernels.h).
__device__ inline void Accumulate(const KernelCamera& cam, const float* m6, float xb, float yb, float iz, float* acc) {
  const float xy = xb * yb;
  const float A[6] = {cam.fx * iz, 0.0f, -cam.fx * iz * xb, -cam.fx * xy, fmaf(cam.fx * xb, xb, cam.fx), -cam.fx * yb};
  const float B[6] = {0.0f, cam.fy * iz, -cam.fy * iz * yb, -fmaf(cam.fy * yb, yb, cam.fy), cam.fy * xy, cam.fy * xb};
  float ud = 0.0f, vd = 0.0f;
  for (int i = 0; i < 6; ++i) {
    ud = fmaf(A[i], m6[i], ud);
    vd = fmaf(B[i], m6[i], vd);
  }
  const float c = cam.blur_a / fmaf(cam.blur_a, fmaf(ud, ud, vd * vd), cam.sigma2);
  float g[6];
  for (int i = 0; i < 6; ++i) g[i] = fmaf(ud, A[i], vd * B[i]);
  int e = 0;
  for (int a = 0; a < 6; ++a)
    for (int b = a; b < 6; ++b, ++e) acc[e] = fmaf(-c * g[a], g[b], fmaf(A[a], A[b], fmaf(B[a], B[b], acc[e])));
}

__global__ void PoseKernel(KernelCamera cam, const float* __restrict__ fx, const float* __restrict__ fy,
                           const float* __restrict__ fz, int nf, const float* __restrict__ poses, size_t stride,
                           double scale, int min_visible, double* pos_std, int* visible, unsigned char* ok) {
  const int p = blockIdx.x;
  __shared__ float pc[kPoseFields];
  if (threadIdx.x < kPoseFields) pc[threadIdx.x] = poses[threadIdx.x * stride + p];
  __syncthreads();
  const float* R = pc + kPoseR00;
  const float m6[6] = {pc[kPoseK0], pc[kPoseK1], pc[kPoseK2], pc[kPoseW0], pc[kPoseW1], pc[kPoseW2]};
  float acc[kInfoEntries];
  for (float& a : acc) a = 0.0f;
  int nv = 0;
  for (int k = threadIdx.x; k < nf; k += blockDim.x) {
    const float px = fx[k], py = fy[k], pz = fz[k];
    const float X = fmaf(R[0], px, fmaf(R[1], py, fmaf(R[2], pz, -pc[kPoseO0])));
    const float Y = fmaf(R[3], px, fmaf(R[4], py, fmaf(R[5], pz, -pc[kPoseO1])));
    const float Z = fmaf(R[6], px, fmaf(R[7], py, fmaf(R[8], pz, -pc[kPoseO2])));
    if (!(Z > cam.z_min && Z < cam.z_max)) continue;
    const float iz = 1.0f / Z, xb = X * iz, yb = Y * iz;
    const float u = fmaf(cam.fx, xb, cam.cx), v = fmaf(cam.fy, yb, cam.cy);
    if (!(u >= 0.0f && u < cam.width && v >= 0.0f && v < cam.height)) continue;
    ++nv;
    Accumulate(cam, m6, xb, yb, iz, acc);
  }
  __shared__ double part[kInfoEntries][kWarps];
  __shared__ int vpart[kWarps];
  const int warp = threadIdx.x / 32, lane = threadIdx.x % 32;
  for (int e = 0; e < kInfoEntries; ++e) {
    float s = acc[e];
    for (int off = 16; off > 0; off /= 2) s += __shfl_down_sync(0xffffffffu, s, off);
    if (lane == 0) part[e][warp] = s;
  }
  for (int off = 16; off > 0; off /= 2) nv += __shfl_down_sync(0xffffffffu, nv, off);
  if (lane == 0) vpart[warp] = nv;
  __syncthreads();
  if (threadIdx.x != 0) return;
  double info[kInfoEntries];
  int total = 0;
  for (int w = 0; w < kWarps; ++w) total += vpart[w];
  for (int e = 0; e < kInfoEntries; ++e) {
    double s = 0.0;
    for (int w = 0; w < kWarps; ++w) s += part[e][w];
    info[e] = s;
  }
  double sd[3] = {0.0, 0.0, 0.0};
  const bool good = total >= min_visible && PositionStdFromInformation(info, scale, sd);
  visible[p] = total;
  ok[p] = good ? 1 : 0;
  for (int i = 0; i < 3; ++i) pos_std[3 * p + i] = sd[i];
}

template <typename T>
bool Reserve(T** ptr, size_t* cap, size_t n, std::string* error) {
  if (n <= *cap) return true;
  if (*ptr != nullptr) cudaFree(*ptr);
  *ptr = nullptr;
  *cap = 0;
  const cudaError_t e = cudaMalloc(reinterpret_cast<void**>(ptr), n * sizeof(T));
  if (e != cudaSuccess) {
    *error = Error("cudaMalloc", e);
    return false;
  }
  *cap = n;
  return true;
}

}  // namespace

struct Context::Buffers {
  float* features = nullptr;
  size_t features_cap = 0;
  size_t features_stride = 0;
  int feature_count = 0;
  float* poses = nullptr;
  size_t poses_cap = 0;
  double* pos_std = nullptr;
  size_t pos_std_cap = 0;
  int* visible = nullptr;
  size_t visible_cap = 0;
  unsigned char* ok = nullptr;
  size_t ok_cap = 0;
};

bool DeviceAvailable(std::string* why) {
  int n = 0;
  const cudaError_t e = cudaGetDeviceCount(&n);
  if (e != cudaSuccess) {
    *why = "no CUDA device found (" + Error("cudaGetDeviceCount", e) + ")";
    return false;
  }
  if (n == 0) {
    *why = "no CUDA device found";
    return false;
  }
  return true;
}

std::unique_ptr<Context> Context::Create(std::string* error) {
  if (!DeviceAvailable(error)) return nullptr;
  cudaDeviceProp prop;
  const cudaError_t e = cudaGetDeviceProperties(&prop, 0);
  if (e != cudaSuccess) {
    *error = Error("cudaGetDeviceProperties", e);
    return nullptr;
  }
  std::unique_ptr<Context> ctx(new Context());
  ctx->b_ = std::make_unique<Buffers>();
  ctx->device_name_ = std::string(prop.name) + ", sm_" + std::to_string(prop.major) + std::to_string(prop.minor);
  return ctx;
}

Context::~Context() {
  if (!b_) return;
  cudaFree(b_->features);
  cudaFree(b_->poses);
  cudaFree(b_->pos_std);
  cudaFree(b_->visible);
  cudaFree(b_->ok);
}

bool Context::UploadFeatures(const FeatureTable& f, std::string* error) {
  const size_t stride = static_cast<size_t>(f.y - f.x);
  if (!Reserve(&b_->features, &b_->features_cap, 3 * stride, error)) return false;
  const cudaError_t e = cudaMemcpy(b_->features, f.x, 3 * stride * sizeof(float), cudaMemcpyHostToDevice);
  if (e != cudaSuccess) {
    *error = Error("cudaMemcpy features", e);
    return false;
  }
  b_->features_stride = stride;
  b_->feature_count = f.count;
  return true;
}

bool Context::EvaluatePoses(const KernelCamera& camera, const PoseTable& poses, int num_poses, double scale,
                            int min_visible, double* pos_std, int* visible, unsigned char* ok, std::string* error) {
  if (num_poses == 0) return true;
  const size_t n = static_cast<size_t>(num_poses);
  if (!Reserve(&b_->poses, &b_->poses_cap, kPoseFields * poses.stride, error) ||
      !Reserve(&b_->pos_std, &b_->pos_std_cap, 3 * n, error) || !Reserve(&b_->visible, &b_->visible_cap, n, error) ||
      !Reserve(&b_->ok, &b_->ok_cap, n, error))
    return false;
  cudaError_t e = cudaMemcpy(b_->poses, poses.data, kPoseFields * poses.stride * sizeof(float), cudaMemcpyHostToDevice);
  if (e != cudaSuccess) {
    *error = Error("cudaMemcpy poses", e);
    return false;
  }
  const float* f = b_->features;
  const size_t fs = b_->features_stride;
  PoseKernel<<<num_poses, kThreads>>>(camera, f, f + fs, f + 2 * fs, b_->feature_count, b_->poses, poses.stride, scale,
                                      min_visible, b_->pos_std, b_->visible, b_->ok);
  if ((e = cudaGetLastError()) != cudaSuccess || (e = cudaDeviceSynchronize()) != cudaSuccess) {
    *error = Error("PoseKernel", e);
    return false;
  }
  if ((e = cudaMemcpy(pos_std, b_->pos_std, 3 * n * sizeof(double), cudaMemcpyDeviceToHost)) != cudaSuccess ||
      (e = cudaMemcpy(visible, b_->visible, n * sizeof(int), cudaMemcpyDeviceToHost)) != cudaSuccess ||
      (e = cudaMemcpy(ok, b_->ok, n * sizeof(unsigned char), cudaMemcpyDeviceToHost)) != cudaSuccess) {
    *error = Error("cudaMemcpy results", e);
    return false;
  }
  return true;
}

}  // namespace paplan::kernels::cuda
