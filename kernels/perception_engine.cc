#include "paplan/kernels/perception_engine.h"

#include <hwy/aligned_allocator.h>

#include <algorithm>
#include <cstring>

#include "paplan/core/check.h"
#include "paplan/kernels/perception_simd.h"
#if defined(PAPLAN_HAVE_CUDA)
#include "perception_cuda.h"
#endif

namespace paplan::kernels {

using core::CandidateBatch;
using core::Stage;
using core::Status;

const char* ToString(Backend b) {
  switch (b) {
    case Backend::kScalar: return "scalar";
    case Backend::kSimd: return "simd";
    case Backend::kCuda: return "cuda";
  }
  return "unknown";
}

core::Expected<Backend> ParseBackend(std::string_view name) {
  for (Backend b : {Backend::kScalar, Backend::kSimd, Backend::kCuda})
    if (name == ToString(b)) return b;
  return Status::InvalidArgument("backend: \"" + std::string(name) + "\" is not one of scalar, simd, cuda");
}

Status CheckBackend(Backend b) {
  if (b != Backend::kCuda) return Status::Ok();
#if defined(PAPLAN_HAVE_CUDA)
  std::string why;
  if (!cuda::DeviceAvailable(&why)) return Status::Unavailable("cuda: " + why);
  return Status::Ok();
#else
  return Status::Unavailable("cuda: not built (nvcc was not found at configure time, or PAPLAN_WITH_CUDA=OFF)");
#endif
}

Status PerceptionEngine::EvaluatePending(CandidateBatch* batch, PerceptionDetail* detail) {
  std::vector<int> lanes;
  for (int i = 0; i < batch->size(); ++i)
    if (batch->stage()[i] == Stage::kPending) lanes.push_back(i);
  return Evaluate(batch, lanes.data(), static_cast<int>(lanes.size()), detail);
}

Backend FastestBackend() { return CheckBackend(Backend::kCuda).ok() ? Backend::kCuda : Backend::kSimd; }

namespace {

void StartDetail(const CandidateBatch& batch, PerceptionDetail* detail) {
  if (detail == nullptr) return;
  detail->first.assign(static_cast<std::size_t>(batch.size()) + 1, 0);
  detail->samples.clear();
}

// Closes lane i's sample range (lanes are visited in ascending order; skipped lanes get none).
void CloseDetailLane(int lane, int batch_size, PerceptionDetail* detail) {
  if (detail == nullptr) return;
  const int end = static_cast<int>(detail->samples.size());
  for (int j = lane + 1; j <= batch_size; ++j) detail->first[static_cast<std::size_t>(j)] = end;
}

void SetResult(CandidateBatch* batch, int lane, bool degenerate, double c_perc) {
  batch->c_perc()[lane] = degenerate ? kInfiniteCost : c_perc;
  if (degenerate) batch->stage()[lane] = Stage::kPerceptionDegenerate;
}

[[maybe_unused]] bool Ascending(const int* lanes, int count, int size) {
  for (int i = 0; i < count; ++i)
    if (lanes[i] < 0 || lanes[i] >= size || (i > 0 && lanes[i] <= lanes[i - 1])) return false;
  return true;
}

// ------------------------------------------------------------------------------------------
// What every backend keeps of the scene, and the checks every Evaluate starts with.
class EngineBase : public PerceptionEngine {
 public:
  Status SetScene(const core::Camera& camera, const core::PerceptionConfig& perception,
                  const std::vector<core::Vec3>& features) final {
    if (Status s = camera.Validate(); !s.ok()) return s;
    if (!(perception.sample_dt > 0.0)) return Status::InvalidArgument("perception.sample_dt: must be > 0");
    camera_ = camera;
    perception_ = perception;
    features_ = features;
    has_scene_ = true;
    SceneChanged();
    return Status::Ok();
  }

  Status Evaluate(CandidateBatch* batch, const int* lanes, int count, PerceptionDetail* detail,
                  const CostCut* cut) final {
    if (!has_scene_) return Status::Internal("PerceptionEngine::Evaluate: SetScene was not called");
    PAPLAN_DCHECK(Ascending(lanes, count, batch->size()));
    StartDetail(*batch, detail);
    if (count == 0) {
      CloseDetailLane(-1, batch->size(), detail);
      return Status::Ok();
    }
    // The detail lists every sample, so it needs every lane to the end.
    return EvaluateLanes(batch, lanes, count, detail, detail == nullptr ? cut : nullptr);
  }

 protected:
  virtual void SceneChanged() {}
  // lanes: ascending real lanes, count > 0; detail already started; cut only without detail.
  virtual Status EvaluateLanes(CandidateBatch* batch, const int* lanes, int count, PerceptionDetail* detail,
                               const CostCut* cut) = 0;

  core::Camera camera_;
  core::PerceptionConfig perception_;
  std::vector<core::Vec3> features_;

 private:
  bool has_scene_ = false;
};

// ------------------------------------------------------------------------------------------
// kScalar: the float64 reference, candidate by candidate.
class ScalarEngine final : public EngineBase {
 public:
  Backend backend() const override { return Backend::kScalar; }
  std::string description() const override { return "scalar (float64 reference)"; }

 protected:
  // The oracle evaluates every lane to the end (CostCut allows that).
  Status EvaluateLanes(CandidateBatch* batch, const int* lanes, int count, PerceptionDetail* detail,
                       const CostCut*) override {
    for (int li = 0; li < count; ++li) {
      const int lane = lanes[li];
      const core::Trajectory traj = batch->trajectory(lane);
      const auto poses = SamplePoses(traj, batch->yaw_profile(lane), perception_.sample_dt);
      PerceptionCost pc = PerceptionCostReference(poses, camera_, features_, perception_.min_visible_features);
      SetResult(batch, lane, pc.degenerate, pc.c_perc);
      if (detail != nullptr) detail->samples.insert(detail->samples.end(), pc.samples.begin(), pc.samples.end());
      CloseDetailLane(lane, batch->size(), detail);
    }
    return Status::Ok();
  }
};

// ------------------------------------------------------------------------------------------
// The float32 backends share sampling (the SIMD sampler) and the per-candidate reduction; they
// differ in how the poses become (visible, pos_std, ok).
class FloatEngine : public EngineBase {
 public:
  FloatEngine() : kernels_(SelectSimdKernels()) {}

 protected:
  void SceneChanged() override {
    kcam_ = MakeKernelCamera(camera_);
    features_dirty_ = true;
  }

  Status EvaluateLanes(CandidateBatch* batch, const int* lanes, int count, PerceptionDetail* detail,
                       const CostCut* cut) override {
    // The first candidate's start is the float origin O (perception_kernels.h).
    const core::Vec3 origin = batch->p0(lanes[0]);
    if (features_dirty_ || origin != origin_) {
      origin_ = origin;
      sampling_ = MakeSamplingParams(camera_, origin_);
      features_f_.Assign(features_, origin_);
      if (Status s = FeaturesChanged(); !s.ok()) return s;
      features_dirty_ = false;
    }
    first_pose_.assign(static_cast<std::size_t>(count) + 1, 0);
    for (std::size_t i = 0; i < static_cast<std::size_t>(count); ++i)
      first_pose_[i + 1] =
          first_pose_[i] + PerceptionSampleCount(batch->T()[lanes[i]], perception_.sample_dt);
    const int total = first_pose_.back();
    if (!EnsurePoseCapacity(total))
      return Status::Internal("perception: cannot allocate the pose buffers for " + std::to_string(total) + " poses");
    kernels_.sample_poses(*batch, lanes, first_pose_.data(), count, sampling_, poses_, t_.get());
    pos_std_.resize(3 * static_cast<std::size_t>(total));
    visible_.resize(static_cast<std::size_t>(total));
    ok_.resize(static_cast<std::size_t>(total));
    if (cut != nullptr && CanCut()) return EvaluateWithCut(batch, lanes, count, *cut);
    if (Status s = EvaluatePoses(0, total); !s.ok()) return s;

    for (std::size_t i = 0; i < static_cast<std::size_t>(count); ++i) {
      const int lane = lanes[i];
      const int a = first_pose_[i], b = first_pose_[i + 1];
      double sum = 0.0;
      bool degenerate = false;
      for (int p = a; p < b; ++p) {
        const double* s = &pos_std_[3 * static_cast<std::size_t>(p)];
        if (ok_[static_cast<std::size_t>(p)]) {
          sum += s[0] + s[1] + s[2];
        } else {
          degenerate = true;
        }
        if (detail != nullptr) {
          SampleCost sc;
          sc.t = t_[static_cast<std::size_t>(p)];
          sc.visible = visible_[static_cast<std::size_t>(p)];
          sc.degenerate = !ok_[static_cast<std::size_t>(p)];
          if (!sc.degenerate) sc.pos_std = core::Vec3(s[0], s[1], s[2]);
          detail->samples.push_back(sc);
        }
      }
      SetResult(batch, lane, degenerate, sum / (3.0 * static_cast<double>(b - a)));
      CloseDetailLane(lane, batch->size(), detail);
    }
    return Status::Ok();
  }

  // Writes visible_, pos_std_ and ok_ for poses [first, first + count) of poses_.
  virtual Status EvaluatePoses(int first, int count) = 0;
  // Whether EvaluatePoses is cheap enough on a few poses for the cut to pay (not on a device).
  virtual bool CanCut() const { return false; }
  // Called after features_f_ was rebuilt (e.g. to upload it).
  virtual Status FeaturesChanged() { return Status::Ok(); }

  FeatureTable feature_table() const { return features_f_.table(); }

  SimdKernels kernels_;
  KernelCamera kcam_{};
  PoseTable poses_;
  std::vector<int> first_pose_;
  std::vector<double> pos_std_;
  std::vector<int> visible_;
  std::vector<unsigned char> ok_;

 private:
  // false when the allocation fails (the buffers are then empty and the next call retries).
  bool EnsurePoseCapacity(int total) {
    const std::size_t need = static_cast<std::size_t>(total) + kFeaturePad;
    if (need <= poses_.stride && t_) return true;
    const std::size_t stride = std::max<std::size_t>(need, 2 * poses_.stride);
    pose_storage_ = hwy::AllocateAligned<float>(stride * kPoseFields);
    t_ = hwy::AllocateAligned<double>(stride);
    if (!pose_storage_ || !t_) {
      pose_storage_.reset();
      t_.reset();
      poses_ = PoseTable{nullptr, 0};
      return false;
    }
    std::fill(pose_storage_.get(), pose_storage_.get() + stride * kPoseFields, 0.0f);
    poses_ = PoseTable{pose_storage_.get(), stride};
    return true;
  }

  // Lane by lane, kCutPoses samples at a time: the sum runs in the same order as without the
  // cut, so a lane that is not cut gets the identical c_perc.
  Status EvaluateWithCut(CandidateBatch* batch, const int* lanes, int count, const CostCut& cut) {
    for (std::size_t i = 0; i < static_cast<std::size_t>(count); ++i) {
      const int lane = lanes[i];
      const int a = first_pose_[i], b = first_pose_[i + 1];
      const double samples3 = 3.0 * static_cast<double>(b - a);
      const double c_speed = batch->c_speed()[lane];
      double sum = 0.0;
      bool degenerate = false, cut_here = false;
      for (int p0 = a; p0 < b && !degenerate && !cut_here; p0 += kCutPoses) {
        const int n = std::min(kCutPoses, b - p0);
        if (Status s = EvaluatePoses(p0, n); !s.ok()) return s;
        for (int p = p0; p < p0 + n; ++p) {
          const double* s = &pos_std_[3 * static_cast<std::size_t>(p)];
          if (!ok_[static_cast<std::size_t>(p)]) {
            degenerate = true;
            break;
          }
          sum += s[0] + s[1] + s[2];
        }
        cut_here = !degenerate && p0 + n < b && TotalCost(cut.k_perc, sum / samples3, c_speed) > cut.c_max;
      }
      SetResult(batch, lane, degenerate, sum / samples3);
      if (cut_here) batch->stage()[lane] = Stage::kPerceptionCut;
    }
    return Status::Ok();
  }

  static constexpr int kCutPoses = 8;

  FeatureBuffer features_f_;
  hwy::AlignedFreeUniquePtr<float[]> pose_storage_;
  hwy::AlignedFreeUniquePtr<double[]> t_;
  SamplingParams sampling_{};
  core::Vec3 origin_ = core::Vec3::Zero();
  bool features_dirty_ = true;
};

// ------------------------------------------------------------------------------------------
// kSimd: Highway kernels on this core.
class SimdEngine final : public FloatEngine {
 public:
  Backend backend() const override { return Backend::kSimd; }
  std::string description() const override {
    return std::string("simd (") + kernels_.target + ", " + std::to_string(kernels_.float_lanes) + " float lanes)";
  }

 protected:
  bool CanCut() const override { return true; }
  Status EvaluatePoses(int first, int count) override {
    const FeatureTable f = feature_table();
    const std::size_t scratch = 3 * (static_cast<std::size_t>(f.count) + 2 * kFeaturePad);
    if (scratch > scratch_size_) {
      scratch_ = hwy::AllocateAligned<float>(scratch);
      scratch_size_ = scratch;
    }
    // Poses in chunks so that the float64 Λ buffer stays small and in cache.
    const InformationFn information = kernels_.information;
    const double scale = 1.0 / static_cast<double>(kcam_.sigma2);
    for (int p0 = first; p0 < first + count; p0 += kChunk) {
      const int n = std::min(kChunk, first + count - p0);
      const std::size_t p = static_cast<std::size_t>(p0);
      information(kcam_, f, poses_, p0, n, scratch_.get(), info_.get(), kInfoStride, &visible_[p]);
      kernels_.finish(info_.get(), kInfoStride, &visible_[p], n, scale, perception_.min_visible_features,
                      &pos_std_[3 * p], &ok_[p]);
    }
    return Status::Ok();
  }

 private:
  static constexpr int kChunk = 64;
  static constexpr std::size_t kInfoStride = kChunk + kFeaturePad;
  hwy::AlignedFreeUniquePtr<float[]> scratch_;
  std::size_t scratch_size_ = 0;
  // Λ of one chunk of poses, structure of arrays; zeroed once so that the finish's full-width
  // loads past the chunk's end read finite values.
  hwy::AlignedFreeUniquePtr<double[]> info_ = [] {
    auto p = hwy::AllocateAligned<double>(kInfoEntries * kInfoStride);
    std::fill(p.get(), p.get() + kInfoEntries * kInfoStride, 0.0);
    return p;
  }();
};

#if defined(PAPLAN_HAVE_CUDA)
// ------------------------------------------------------------------------------------------
// kCuda: sampling on the host (SIMD), Λ and the finish on the device.
class CudaEngine final : public FloatEngine {
 public:
  explicit CudaEngine(std::unique_ptr<cuda::Context> ctx) : ctx_(std::move(ctx)) {}
  Backend backend() const override { return Backend::kCuda; }
  std::string description() const override { return "cuda (" + ctx_->device_name() + ")"; }

 protected:
  Status FeaturesChanged() override {
    std::string error;
    if (!ctx_->UploadFeatures(feature_table(), &error)) return Status::Internal("cuda: " + error);
    return Status::Ok();
  }
  Status EvaluatePoses([[maybe_unused]] int first, int total) override {
    // Called with every pose (CanCut is false).
    PAPLAN_DCHECK(first == 0);
    std::string error;
    if (!ctx_->EvaluatePoses(kcam_, poses_, total, 1.0 / static_cast<double>(kcam_.sigma2),
                             perception_.min_visible_features, pos_std_.data(), visible_.data(), ok_.data(), &error))
      return Status::Internal("cuda: " + error);
    return Status::Ok();
  }

 private:
  std::unique_ptr<cuda::Context> ctx_;
};
#endif

}  // namespace

core::Expected<std::unique_ptr<PerceptionEngine>> MakePerceptionEngine(Backend backend) {
  if (Status s = CheckBackend(backend); !s.ok()) return s;
  switch (backend) {
    case Backend::kScalar: return std::unique_ptr<PerceptionEngine>(new ScalarEngine());
    case Backend::kSimd: return std::unique_ptr<PerceptionEngine>(new SimdEngine());
    case Backend::kCuda: {
#if defined(PAPLAN_HAVE_CUDA)
      std::string error;
      std::unique_ptr<cuda::Context> ctx = cuda::Context::Create(&error);
      if (!ctx) return Status::Unavailable("cuda: " + error);
      return std::unique_ptr<PerceptionEngine>(new CudaEngine(std::move(ctx)));
#else
      break;
#endif
    }
  }
  return Status::Unavailable(std::string(ToString(backend)) + ": not built");
}

}  // namespace paplan::kernels
