// The two information kernels that lost the vectorisation-axis measurement (bench/information_axis.h),
// compiled once per Highway target like the product's kernel and built from the same parts
// (kernels/information_kernels-inl.h).
#include "information_axis.h"

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "information_axis_bench.cc"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include "information_kernels-inl.h"

HWY_BEFORE_NAMESPACE();
namespace paplan::kernels {
namespace HWY_NAMESPACE {

// Lanes = features in one pass, invisible lanes masked (the alternative to compaction).
void InformationMasked(const KernelCamera& camera, const FeatureTable& f, const PoseTable& poses, int first,
                       int count, float* /*scratch*/, double* info_out, std::size_t info_stride,
                       int* visible_out) {
  const hn::ScalableTag<float> d;
  using V = hn::Vec<decltype(d)>;
  const int N = static_cast<int>(hn::Lanes(d));
  const CameraConsts<V> cc = MakeCameraConsts(d, camera);
  ForEachPose(d, poses, first, count, info_out, info_stride, visible_out, [&](const V* R, const V* no, const V* m6, V* acc) {
    int nv = 0;
    for (int i = 0; i < f.count; i += N) {
      V xb, yb, iz;
      auto vis = Project(d, cc, R, no, hn::Load(d, f.x + i), hn::Load(d, f.y + i), hn::Load(d, f.z + i), &xb, &yb, &iz);
      if (i + N > f.count) vis = hn::And(vis, hn::FirstN(d, static_cast<std::size_t>(f.count - i)));
      nv += static_cast<int>(hn::CountTrue(d, vis));
      Accumulate<true>(d, cc, m6, hn::IfThenElseZero(vis, xb), hn::IfThenElseZero(vis, yb),
                       hn::IfThenElseZero(vis, iz), vis, acc);
    }
    return nv;
  });
}

// Lanes = poses (flattened over samples and candidates), features broadcast, invisible lanes
// masked. Needs no horizontal sums, but cannot skip invisible feature-poses.
void InformationAcrossPoses(const KernelCamera& camera, const FeatureTable& f, const PoseTable& poses, int first,
                            int count, float* /*scratch*/, double* info_out, std::size_t info_stride,
                            int* visible_out) {
  const hn::ScalableTag<float> d;
  using V = hn::Vec<decltype(d)>;
  const int N = static_cast<int>(hn::Lanes(d));
  const CameraConsts<V> cc = MakeCameraConsts(d, camera);
  constexpr int kMaxLanes = HWY_MAX_BYTES / sizeof(float);
  HWY_ALIGN float lanes[kInfoEntries][kMaxLanes];
  HWY_ALIGN float visible[kMaxLanes];
  for (int q0 = 0; q0 < count; q0 += N) {
    const std::size_t p = static_cast<std::size_t>(first + q0);
    V R[9], o[3], m6[6];
    // The pose table has kFeaturePad rows of slack, so a full-width load stays in bounds; the
    // lanes past `count` are never stored.
    for (int i = 0; i < 9; ++i) R[i] = hn::LoadU(d, poses.field(kPoseR00 + i) + p);
    for (int i = 0; i < 3; ++i) {
      o[i] = hn::Neg(hn::LoadU(d, poses.field(kPoseO0 + i) + p));
      m6[i] = hn::LoadU(d, poses.field(kPoseK0 + i) + p);
      m6[3 + i] = hn::LoadU(d, poses.field(kPoseW0 + i) + p);
    }
    V acc[kInfoEntries];
    for (V& a : acc) a = cc.zero;
    V nv = cc.zero;
    for (int k = 0; k < f.count; ++k) {
      V xb, yb, iz;
      const auto vis =
          Project(d, cc, R, o, hn::Set(d, f.x[k]), hn::Set(d, f.y[k]), hn::Set(d, f.z[k]), &xb, &yb, &iz);
      nv = hn::Add(nv, hn::IfThenElseZero(vis, cc.one));
      Accumulate<true>(d, cc, m6, hn::IfThenElseZero(vis, xb), hn::IfThenElseZero(vis, yb), hn::IfThenElseZero(vis, iz),
                       vis, acc);
    }
    for (int e = 0; e < kInfoEntries; ++e) hn::Store(acc[e], d, lanes[e]);
    hn::Store(nv, d, visible);
    const int m = count - q0 < N ? count - q0 : N;
    for (int l = 0; l < m; ++l) {
      for (int e = 0; e < kInfoEntries; ++e)
        info_out[static_cast<std::size_t>(e) * info_stride + static_cast<std::size_t>(q0 + l)] =
            static_cast<double>(lanes[e][l]);
      visible_out[q0 + l] = static_cast<int>(visible[l]);
    }
  }
}

}  // namespace HWY_NAMESPACE
}  // namespace paplan::kernels
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace paplan::kernels {

HWY_EXPORT(InformationMasked);
HWY_EXPORT(InformationAcrossPoses);

namespace {

// The chosen target's functions, not the first-call trampolines (as SelectSimdKernels).
InformationFn Masked() {
  hwy::GetChosenTarget().Update(hwy::SupportedTargets());
  return &HWY_DYNAMIC_DISPATCH(InformationMasked);
}

InformationFn AcrossPoses() {
  hwy::GetChosenTarget().Update(hwy::SupportedTargets());
  return &HWY_DYNAMIC_DISPATCH(InformationAcrossPoses);
}

}  // namespace
}  // namespace paplan::kernels

namespace paplan::bench {

kernels::InformationFn MaskedInformationKernel() { return kernels::Masked(); }
kernels::InformationFn AcrossPosesInformationKernel() { return kernels::AcrossPoses(); }

}  // namespace paplan::bench
#endif  // HWY_ONCE
