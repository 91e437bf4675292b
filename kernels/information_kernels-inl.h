// The building blocks of the float32 information kernels (perception_kernels.h, SPEC §6), per
// Highway target: the camera's constants, a feature's projection and visibility, the 21-entry
// update of σ_n² Λ, and the per-pose frame of the lanes = features kernels. perception_simd.cc
// builds the product's kernel from them; bench/information_axis_bench.cc the variants that the
// vectorisation-axis measurement retired (docs/results/kernels.md). Include it after
// <hwy/highway.h>, once per target (the toggle below), as Highway's -inl.h headers are.
#if defined(PAPLAN_KERNELS_INFORMATION_KERNELS_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef PAPLAN_KERNELS_INFORMATION_KERNELS_INL_H_
#undef PAPLAN_KERNELS_INFORMATION_KERNELS_INL_H_
#else
#define PAPLAN_KERNELS_INFORMATION_KERNELS_INL_H_
#endif

#include <hwy/highway.h>

#include <cstddef>

#include "paplan/kernels/perception_kernels.h"

HWY_BEFORE_NAMESPACE();
namespace paplan::kernels {
namespace HWY_NAMESPACE {

namespace hn = hwy::HWY_NAMESPACE;

template <class V>
struct CameraConsts {
  V fx, fy, cx, cy, width, height, z_min, z_max, blur_a, sigma2, zero, one;
};

template <class D>
CameraConsts<hn::Vec<D>> MakeCameraConsts(D d, const KernelCamera& c) {
  return {hn::Set(d, c.fx),    hn::Set(d, c.fy),     hn::Set(d, c.cx),     hn::Set(d, c.cy),
          hn::Set(d, c.width), hn::Set(d, c.height), hn::Set(d, c.z_min),  hn::Set(d, c.z_max),
          hn::Set(d, c.blur_a), hn::Set(d, c.sigma2), hn::Zero(d),         hn::Set(d, 1.0f)};
}

// Camera-frame coordinates of features (px, py, pz relative to O) at a pose, and visibility.
template <class D, class V = hn::Vec<D>>
HWY_INLINE hn::Mask<D> Project(D, const CameraConsts<V>& cc, const V* R, const V* no, V px, V py, V pz, V* xb, V* yb,
                               V* iz) {
  // no = −o, negated once per pose.
  const V X = hn::MulAdd(R[0], px, hn::MulAdd(R[1], py, hn::MulAdd(R[2], pz, no[0])));
  const V Y = hn::MulAdd(R[3], px, hn::MulAdd(R[4], py, hn::MulAdd(R[5], pz, no[1])));
  const V Z = hn::MulAdd(R[6], px, hn::MulAdd(R[7], py, hn::MulAdd(R[8], pz, no[2])));
  const auto in_depth = hn::And(hn::Gt(Z, cc.z_min), hn::Lt(Z, cc.z_max));
  *iz = hn::Div(cc.one, Z);
  *xb = hn::Mul(X, *iz);
  *yb = hn::Mul(Y, *iz);
  const V u = hn::MulAdd(cc.fx, *xb, cc.cx), v = hn::MulAdd(cc.fy, *yb, cc.cy);
  const auto in_u = hn::And(hn::Ge(u, cc.zero), hn::Lt(u, cc.width));
  const auto in_v = hn::And(hn::Ge(v, cc.zero), hn::Lt(v, cc.height));
  return hn::And(in_depth, hn::And(in_u, in_v));
}

// Adds j1 j1ᵀ + j2 j2ᵀ − c g gᵀ of the lanes' features to the 21 accumulators. With kMasked,
// lanes outside `m` add nothing (their inputs must still be finite).
template <bool kMasked, class D, class V = hn::Vec<D>>
HWY_INLINE void Accumulate(D, const CameraConsts<V>& cc, const V* m6, V xb, V yb, V iz, hn::Mask<D> m, V* acc) {
  // j1 = fx [ι, 0, −x̄ι, −x̄ȳ, 1 + x̄², −ȳ], j2 = fy [0, ι, −ȳι, −(1 + ȳ²), x̄ȳ, x̄].
  const V xy = hn::Mul(xb, yb);
  const V a0 = hn::Mul(cc.fx, iz);
  const V a2 = hn::Neg(hn::Mul(a0, xb));
  const V a3 = hn::Neg(hn::Mul(cc.fx, xy));
  const V a4 = hn::MulAdd(hn::Mul(cc.fx, xb), xb, cc.fx);
  const V a5 = hn::Neg(hn::Mul(cc.fx, yb));
  const V b1 = hn::Mul(cc.fy, iz);
  const V b2 = hn::Neg(hn::Mul(b1, yb));
  const V b3 = hn::Neg(hn::MulAdd(hn::Mul(cc.fy, yb), yb, cc.fy));
  const V b4 = hn::Mul(cc.fy, xy);
  const V b5 = hn::Mul(cc.fy, xb);
  // −ḃ = J m: the sign does not matter below.
  const V ud = hn::MulAdd(a0, m6[0], hn::MulAdd(a2, m6[2], hn::MulAdd(a3, m6[3], hn::MulAdd(a4, m6[4], hn::Mul(a5, m6[5])))));
  const V vd = hn::MulAdd(b1, m6[1], hn::MulAdd(b2, m6[2], hn::MulAdd(b3, m6[3], hn::MulAdd(b4, m6[4], hn::Mul(b5, m6[5])))));
  const V n2 = hn::MulAdd(ud, ud, hn::Mul(vd, vd));
  V c = hn::Div(cc.blur_a, hn::MulAdd(cc.blur_a, n2, cc.sigma2));
  const V g[6] = {hn::Mul(ud, a0),
                  hn::Mul(vd, b1),
                  hn::MulAdd(ud, a2, hn::Mul(vd, b2)),
                  hn::MulAdd(ud, a3, hn::Mul(vd, b3)),
                  hn::MulAdd(ud, a4, hn::Mul(vd, b4)),
                  hn::MulAdd(ud, a5, hn::Mul(vd, b5))};
  V A[6] = {a0, cc.zero, a2, a3, a4, a5};
  V B[6] = {cc.zero, b1, b2, b3, b4, b5};
  if (kMasked) {
    c = hn::IfThenElseZero(m, c);
    for (int i = 0; i < 6; ++i) {
      A[i] = hn::IfThenElseZero(m, A[i]);
      B[i] = hn::IfThenElseZero(m, B[i]);
    }
  }
  V h[6];
  for (int i = 0; i < 6; ++i) h[i] = hn::Mul(c, g[i]);
  // Unrolled by hand so that the zeros of j1 (index 1) and j2 (index 0) cost nothing.
  int e = 0;
  for (int a = 0; a < 6; ++a) {
    for (int b = a; b < 6; ++b, ++e) {
      V s = acc[e];
      if (a != 1 && b != 1) s = hn::MulAdd(A[a], A[b], s);
      if (a != 0 && b != 0) s = hn::MulAdd(B[a], B[b], s);
      acc[e] = hn::NegMulAdd(h[a], g[b], s);
    }
  }
}

template <class D, class V = hn::Vec<D>>
HWY_INLINE void PoseVectors(D d, const PoseTable& poses, std::size_t p, V* R, V* no, V* m6) {
  for (int i = 0; i < 9; ++i) R[i] = hn::Set(d, poses.field(kPoseR00 + i)[p]);
  for (int i = 0; i < 3; ++i) {
    no[i] = hn::Set(d, -poses.field(kPoseO0 + i)[p]);
    m6[i] = hn::Set(d, poses.field(kPoseK0 + i)[p]);
    m6[3 + i] = hn::Set(d, poses.field(kPoseW0 + i)[p]);
  }
}

template <class D, class V = hn::Vec<D>>
HWY_INLINE void StoreSums(D d, const V* acc, double* out, std::size_t stride) {
  // Lane sums in float (each lane holds ≤ F/W terms), then float64 for the finish.
  for (int e = 0; e < kInfoEntries; ++e)
    out[static_cast<std::size_t>(e) * stride] = static_cast<double>(hn::GetLane(hn::SumOfLanes(d, acc[e])));
}

// The per-pose frame of the lanes = features kernels: pose constants, 21 accumulators, the
// horizontal sums. body(R, no, m6, acc) accumulates one pose and returns its visible count.
template <class D, class Body>
HWY_INLINE void ForEachPose(D d, const PoseTable& poses, int first, int count, double* info_out,
                            std::size_t info_stride, int* visible_out, const Body& body) {
  using V = hn::Vec<D>;
  for (int q = 0; q < count; ++q) {
    V R[9], no[3], m6[6];
    PoseVectors(d, poses, static_cast<std::size_t>(first + q), R, no, m6);
    V acc[kInfoEntries];
    for (V& a : acc) a = hn::Zero(d);
    visible_out[q] = body(R, no, m6, acc);
    StoreSums(d, acc, info_out + static_cast<std::size_t>(q), info_stride);
  }
}

}  // namespace HWY_NAMESPACE
}  // namespace paplan::kernels
HWY_AFTER_NAMESPACE();

#endif  // include guard (per target)
