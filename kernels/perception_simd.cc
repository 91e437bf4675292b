// The `simd` backend's kernels, compiled once per Highway target (foreach_target) and chosen at
// run time. See perception_simd.h for the contract and perception_kernels.h for the algebra;
// docs/kernels.md for the choice of axis (the variants it was measured against are in
// bench/information_axis_bench.cc).
#include "paplan/kernels/perception_simd.h"

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "perception_simd.cc"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>
#include <hwy/contrib/math/math-inl.h>

#include "information_kernels-inl.h"

#include <algorithm>

#include <cmath>

#include "paplan/core/check.h"
#include "paplan/core/types.h"

HWY_BEFORE_NAMESPACE();
namespace paplan::kernels {
namespace HWY_NAMESPACE {

namespace hn = hwy::HWY_NAMESPACE;

// ---------------------------------------------------------------------------------------------
// Sampling (float64, lanes = the samples of one candidate).
//
// Across samples rather than across candidates: candidates have different N (T differs), so
// lanes over candidates would idle until the longest one ends, while a candidate's samples pad
// at most one vector. Sampling is ~1 % of the work (N poses against N × F feature-poses).

template <class D, class V = hn::Vec<D>>
HWY_INLINE V Horner(D d, const double* c, int n, V t) {
  // c[0] + c[1] t + … + c[n−1] t^(n−1)
  V r = hn::Set(d, c[n - 1]);
  for (int k = n - 2; k >= 0; --k) r = hn::MulAdd(r, t, hn::Set(d, c[k]));
  return r;
}

// ψ as the direction of the horizontal vector (ex, ey), (cos ψ, sin ψ) = e/‖e‖ without atan2,
// and ψ̇ = num/‖e‖² with num = ex ėy − ey ėx; at e = 0, ψ = 0 (atan2(0, 0)) and ψ̇ = 0.
template <class D, class V = hn::Vec<D>>
HWY_INLINE void DirectionYaw(D d, V ex, V ey, V num, V* cpsi, V* spsi, V* rate) {
  const V zero = hn::Zero(d), one = hn::Set(d, 1.0);
  const V r2 = hn::MulAdd(ex, ex, hn::Mul(ey, ey));
  const auto away = hn::Gt(r2, zero);
  const V r2s = hn::IfThenElse(away, r2, one);
  const V inv_r = hn::Div(one, hn::Sqrt(r2s));
  *cpsi = hn::IfThenElse(away, hn::Mul(ex, inv_r), one);
  *spsi = hn::IfThenElseZero(away, hn::Mul(ey, inv_r));
  *rate = hn::IfThenElseZero(away, hn::Div(num, r2s));
}

// The free yaw of a lane's mode (core/yaw_policy.h lists the modes and where each lives): the
// vector twin of FreeYaw in core/yaw_policy.cc, with the lane's parameters `param`
// (CandidateBatch::yaw_param). A new mode is a new case here.
template <class D, class V = hn::Vec<D>>
HWY_INLINE void FreeYaw(D d, core::YawMode mode, const V* param, V t, V T, const V* p, const V* v, const V* acc,
                        V* cpsi, V* spsi, V* rate) {
  switch (mode) {
    case core::YawMode::kFaceGoal: {
      // Facing the goal (param = g_x, g_y): e = g_xy − s_xy, ė = −v, so num = d_y v_x − d_x v_y.
      const V dx = hn::Sub(param[0], p[0]), dy = hn::Sub(param[1], p[1]);
      DirectionYaw(d, dx, dy, hn::NegMulAdd(dx, v[1], hn::Mul(dy, v[0])), cpsi, spsi, rate);
      return;
    }
    case core::YawMode::kFaceVelocity:
      // Facing the velocity: e = v_xy, ė = a_xy, so num = v_x a_y − v_y a_x.
      DirectionYaw(d, v[0], v[1], hn::NegMulAdd(v[1], acc[0], hn::Mul(v[0], acc[1])), cpsi, spsi, rate);
      return;
    case core::YawMode::kAware: {
      // The quintic (param = its coefficients c[0..5]), held at ψ(T) past T.
      const V s = hn::Min(hn::Max(t, hn::Zero(d)), T);
      V psi = param[5], r = hn::Mul(hn::Set(d, 5.0), param[5]);
      for (int k = 4; k >= 0; --k) psi = hn::MulAdd(psi, s, param[k]);
      for (int k = 4; k >= 1; --k) r = hn::MulAdd(r, s, hn::Mul(hn::Set(d, static_cast<double>(k)), param[k]));
      *cpsi = hn::Cos(d, psi);
      *spsi = hn::Sin(d, psi);
      *rate = hn::IfThenZeroElse(hn::Ge(t, T), r);
      return;
    }
  }
  // Not a mode: face +x, as a padding lane does.
  *cpsi = hn::Set(d, 1.0);
  *spsi = hn::Zero(d);
  *rate = hn::Zero(d);
}

void SamplePoses(const core::CandidateBatch& batch, const int* lanes, const int* first_pose, int num_lanes,
                 const SamplingParams& sp, const PoseTable& poses, double* t_out) {
  const hn::ScalableTag<double> d;
  const hn::Rebind<float, decltype(d)> df;
  using V = hn::Vec<decltype(d)>;
  const int N = static_cast<int>(hn::Lanes(d));
  const V one = hn::Set(d, 1.0);
  // t_C = R_CB t_BC, constant per camera.
  double tc[3];
  for (int i = 0; i < 3; ++i)
    tc[i] = sp.R_BC[0 * 3 + i] * sp.t_BC[0] + sp.R_BC[1 * 3 + i] * sp.t_BC[1] + sp.R_BC[2 * 3 + i] * sp.t_BC[2];

  for (int li = 0; li < num_lanes; ++li) {
    const int lane = lanes[li];
    const int n = first_pose[li + 1] - first_pose[li];
    PAPLAN_DCHECK(batch.IsReal(lane) && n >= 1);
    PAPLAN_DCHECK(static_cast<std::size_t>(first_pose[li + 1]) + kFeaturePad <= poses.stride);
    const int base = first_pose[li];
    const double T = batch.T()[lane];
    // Per axis: position, velocity, acceleration and jerk coefficients (ascending).
    double cp[3][6], cv[3][5], ca[3][4], cj[3][3];
    for (int a = 0; a < 3; ++a) {
      for (int k = 0; k < 6; ++k) cp[a][k] = batch.coeff(a, k)[lane];
      for (int k = 0; k < 5; ++k) cv[a][k] = (k + 1) * cp[a][k + 1];
      for (int k = 0; k < 4; ++k) ca[a][k] = (k + 1) * cv[a][k + 1];
      for (int k = 0; k < 3; ++k) cj[a][k] = (k + 1) * ca[a][k + 1];
    }
    const core::YawMode mode = batch.yaw_mode()[lane];
    V param[core::kYawParams];
    for (int k = 0; k < core::kYawParams; ++k) param[k] = hn::Set(d, batch.yaw_param(k)[lane]);
    const int holds = batch.hold_count()[lane];
    const V vT = hn::Set(d, T), vn = hn::Set(d, static_cast<double>(n));
    for (int j0 = 0; j0 < n; j0 += N) {
      // t = jT/N exactly as the reference computes it (j·T, then / N), so that the closed
      // hold intervals [begin, end] classify every sample the same way.
      const V t = hn::Div(hn::Mul(hn::Iota(d, static_cast<double>(j0 + 1)), vT), vn);
      V p[3], v[3], acc[3], jerk[3];
      for (int a = 0; a < 3; ++a) {
        p[a] = Horner(d, cp[a], 6, t);
        v[a] = Horner(d, cv[a], 5, t);
        acc[a] = Horner(d, ca[a], 4, t);
        jerk[a] = Horner(d, cj[a], 3, t);
      }
      // The yaw (SPEC §3): the free yaw of the lane's mode, then the holds resolved on the
      // scalar side (CandidateBatch's hold columns) override it.
      V cpsi, spsi, rate;
      FreeYaw(d, mode, param, t, vT, p, v, acc, &cpsi, &spsi, &rate);
      for (int h = 0; h < holds; ++h) {
        const auto in = hn::And(hn::Ge(t, hn::Set(d, batch.hold_begin(h)[lane])),
                                hn::Le(t, hn::Set(d, batch.hold_end(h)[lane])));
        cpsi = hn::IfThenElse(in, hn::Set(d, batch.hold_cos(h)[lane]), cpsi);
        spsi = hn::IfThenElse(in, hn::Set(d, batch.hold_sin(h)[lane]), spsi);
        rate = hn::IfThenZeroElse(in, rate);
      }
      // Attitude (SPEC §3): z_B = τ/‖τ‖, y_B ∝ z_B × x_C, x_B = y_B × z_B.
      const V tz = hn::Add(acc[2], hn::Set(d, core::kGravity));
      const V f = hn::Sqrt(hn::MulAdd(acc[0], acc[0], hn::MulAdd(acc[1], acc[1], hn::Mul(tz, tz))));
      const V inv_f = hn::Div(one, f);
      const V zb[3] = {hn::Mul(acc[0], inv_f), hn::Mul(acc[1], inv_f), hn::Mul(tz, inv_f)};
      V yb[3] = {hn::Neg(hn::Mul(zb[2], spsi)), hn::Mul(zb[2], cpsi),
                 hn::NegMulAdd(zb[1], cpsi, hn::Mul(zb[0], spsi))};
      const V inv_y = hn::Div(one, hn::Sqrt(hn::MulAdd(yb[0], yb[0], hn::MulAdd(yb[1], yb[1], hn::Mul(yb[2], yb[2])))));
      for (V& c : yb) c = hn::Mul(c, inv_y);
      const V xb[3] = {hn::NegMulAdd(yb[2], zb[1], hn::Mul(yb[1], zb[2])),
                       hn::NegMulAdd(yb[0], zb[2], hn::Mul(yb[2], zb[0])),
                       hn::NegMulAdd(yb[1], zb[0], hn::Mul(yb[0], zb[1]))};
      // Body rates: h = (j − (z_B·j) z_B)/f, p = −h·y_B, q = h·x_B,
      // r = (p z_B·x_C + ψ̇ y_B·y_C)/(x_B·x_C).
      const V zj = hn::MulAdd(zb[0], jerk[0], hn::MulAdd(zb[1], jerk[1], hn::Mul(zb[2], jerk[2])));
      V hv[3];
      for (int a = 0; a < 3; ++a) hv[a] = hn::Mul(hn::NegMulAdd(zj, zb[a], jerk[a]), inv_f);
      const V pr = hn::Neg(hn::MulAdd(hv[0], yb[0], hn::MulAdd(hv[1], yb[1], hn::Mul(hv[2], yb[2]))));
      const V qr = hn::MulAdd(hv[0], xb[0], hn::MulAdd(hv[1], xb[1], hn::Mul(hv[2], xb[2])));
      const V zx = hn::MulAdd(zb[0], cpsi, hn::Mul(zb[1], spsi));
      const V yy = hn::MulAdd(yb[1], cpsi, hn::Neg(hn::Mul(yb[0], spsi)));
      const V xx = hn::MulAdd(xb[0], cpsi, hn::Mul(xb[1], spsi));
      const V rr = hn::Div(hn::MulAdd(pr, zx, hn::Mul(rate, yy)), xx);
      const V omega[3] = {pr, qr, rr};
      // Camera pose: row i of R_CW = Σ_m R_BC(m, i) (column m of R_WB); t_WC = s + R_WB t_BC.
      const V* cols[3] = {xb, yb, zb};
      V R[3][3];
      for (int i = 0; i < 3; ++i)
        for (int c = 0; c < 3; ++c)
          R[i][c] = hn::MulAdd(hn::Set(d, sp.R_BC[0 * 3 + i]), cols[0][c],
                               hn::MulAdd(hn::Set(d, sp.R_BC[1 * 3 + i]), cols[1][c],
                                          hn::Mul(hn::Set(d, sp.R_BC[2 * 3 + i]), cols[2][c])));
      V twc[3];
      for (int c = 0; c < 3; ++c)
        twc[c] = hn::MulAdd(hn::Set(d, sp.t_BC[0]), xb[c],
                            hn::MulAdd(hn::Set(d, sp.t_BC[1]), yb[c],
                                       hn::MulAdd(hn::Set(d, sp.t_BC[2]), zb[c], hn::Sub(p[c], hn::Set(d, sp.origin[c])))));
      V w[3], out[kPoseFields];
      for (int i = 0; i < 3; ++i) {
        w[i] = hn::MulAdd(hn::Set(d, sp.R_BC[0 * 3 + i]), omega[0],
                          hn::MulAdd(hn::Set(d, sp.R_BC[1 * 3 + i]), omega[1],
                                     hn::Mul(hn::Set(d, sp.R_BC[2 * 3 + i]), omega[2])));
        for (int c = 0; c < 3; ++c) out[kPoseR00 + 3 * i + c] = R[i][c];
        out[kPoseO0 + i] = hn::MulAdd(R[i][0], twc[0], hn::MulAdd(R[i][1], twc[1], hn::Mul(R[i][2], twc[2])));
        out[kPoseW0 + i] = w[i];
      }
      // k = w × t_C + R_CW v.
      for (int i = 0; i < 3; ++i) {
        const int a = (i + 1) % 3, b = (i + 2) % 3;
        const V cross = hn::NegMulAdd(w[b], hn::Set(d, tc[a]), hn::Mul(w[a], hn::Set(d, tc[b])));
        out[kPoseK0 + i] =
            hn::Add(cross, hn::MulAdd(R[i][0], v[0], hn::MulAdd(R[i][1], v[1], hn::Mul(R[i][2], v[2]))));
      }
      const std::size_t row = static_cast<std::size_t>(base + j0);
      for (int fi = 0; fi < kPoseFields; ++fi) hn::StoreU(hn::DemoteTo(df, out[fi]), df, poses.field(fi) + row);
      hn::StoreU(t, d, t_out + row);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// The information kernel (float32): information_kernels-inl.h has its parts.

// Lanes = features, in two passes per pose: (1) project every feature and compact the visible
// ones (x̄, ȳ, ι) into scratch, (2) accumulate over the dense visible lanes only.
void InformationCompacted(const KernelCamera& camera, const FeatureTable& f, const PoseTable& poses, int first,
                          int count, float* HWY_RESTRICT scratch, double* info_out, std::size_t info_stride,
                          int* visible_out) {
  const hn::ScalableTag<float> d;
  using V = hn::Vec<decltype(d)>;
  const int N = static_cast<int>(hn::Lanes(d));
  const CameraConsts<V> cc = MakeCameraConsts(d, camera);
  const std::size_t cap = static_cast<std::size_t>(f.count + 2 * kFeaturePad);
  PAPLAN_DCHECK(reinterpret_cast<std::uintptr_t>(scratch) % 64 == 0 && count >= 0);
  PAPLAN_DCHECK(info_stride >= static_cast<std::size_t>(count) + kFeaturePad);
  float* HWY_RESTRICT sx = scratch;
  float* HWY_RESTRICT sy = scratch + cap;
  float* HWY_RESTRICT sz = scratch + 2 * cap;
  ForEachPose(d, poses, first, count, info_out, info_stride, visible_out, [&](const V* R, const V* no, const V* m6, V* acc) {
    int nv = 0;
    for (int i = 0; i < f.count; i += N) {
      V xb, yb, iz;
      auto vis = Project(d, cc, R, no, hn::Load(d, f.x + i), hn::Load(d, f.y + i), hn::Load(d, f.z + i), &xb, &yb, &iz);
      if (i + N > f.count) vis = hn::And(vis, hn::FirstN(d, static_cast<std::size_t>(f.count - i)));
      hn::StoreU(hn::Compress(xb, vis), d, sx + nv);
      hn::StoreU(hn::Compress(yb, vis), d, sy + nv);
      hn::StoreU(hn::Compress(iz, vis), d, sz + nv);
      nv += static_cast<int>(hn::CountTrue(d, vis));
    }
    // Finite values behind the last visible feature, for the masked tail below.
    hn::StoreU(cc.zero, d, sx + nv);
    hn::StoreU(cc.zero, d, sy + nv);
    hn::StoreU(cc.zero, d, sz + nv);
    const auto all = hn::FirstN(d, static_cast<std::size_t>(N));
    int i = 0;
    for (; i + N <= nv; i += N)
      Accumulate<false>(d, cc, m6, hn::LoadU(d, sx + i), hn::LoadU(d, sy + i), hn::LoadU(d, sz + i), all, acc);
    if (i < nv)
      Accumulate<true>(d, cc, m6, hn::LoadU(d, sx + i), hn::LoadU(d, sy + i), hn::LoadU(d, sz + i),
                       hn::FirstN(d, static_cast<std::size_t>(nv - i)), acc);
    return nv;
  });
}

// ---------------------------------------------------------------------------------------------
// The finish (float64, lanes = poses): the Cholesky factorisation of PositionStdFromInformation,
// whose sqrt/div chain is latency-bound one pose at a time, 4–8 poses per vector. Same order of
// operations as the scalar version, so that both flag the same poses as degenerate.
void FinishPoses(const double* info, std::size_t stride, const int* visible, int count, double scale,
                 int min_visible, double* pos_std, unsigned char* ok) {
  const hn::ScalableTag<double> d;
  using V = hn::Vec<decltype(d)>;
  const int N = static_cast<int>(hn::Lanes(d));
  constexpr int kMaxLanes = HWY_MAX_BYTES / sizeof(double);
  const int perm[6] = {3, 4, 5, 0, 1, 2};
  const V vscale = hn::Set(d, scale), zero = hn::Zero(d), one = hn::Set(d, 1.0);
  PAPLAN_DCHECK(stride >= static_cast<std::size_t>(count) + kFeaturePad);
  for (int q0 = 0; q0 < count; q0 += N) {
    const std::size_t p = static_cast<std::size_t>(q0);
    V L[6][6];
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j <= i; ++j) {
        const int a = perm[i] < perm[j] ? perm[i] : perm[j];
        const int b = perm[i] < perm[j] ? perm[j] : perm[i];
        L[i][j] = hn::Mul(vscale, hn::LoadU(d, info + static_cast<std::size_t>(InfoIndex(a, b)) * stride + p));
      }
    auto good = hn::FirstN(d, static_cast<std::size_t>(N));
    for (int j = 0; j < 6; ++j) {
      V dj = L[j][j];
      for (int k = 0; k < j; ++k) dj = hn::NegMulAdd(L[j][k], L[j][k], dj);
      const auto pos = hn::Gt(dj, zero);  // false for NaN, as the scalar !(d > 0)
      good = hn::And(good, pos);
      const V ljj = hn::Sqrt(hn::IfThenElse(pos, dj, one));
      L[j][j] = ljj;
      const V inv = hn::Div(one, ljj);
      for (int i = j + 1; i < 6; ++i) {
        V s = L[i][j];
        for (int k = 0; k < j; ++k) s = hn::NegMulAdd(L[i][k], L[j][k], s);
        L[i][j] = hn::Mul(s, inv);
      }
    }
    const V a = L[3][3], b = L[4][3], c = L[4][4], dd = L[5][3], e = L[5][4], f = L[5][5];
    const V m00 = hn::Div(one, a), m11 = hn::Div(one, c), m22 = hn::Div(one, f);
    const V m10 = hn::Neg(hn::Mul(hn::Mul(b, m00), m11));
    const V m21 = hn::Neg(hn::Mul(hn::Mul(e, m11), m22));
    const V m20 = hn::Neg(hn::Mul(hn::MulAdd(dd, m00, hn::Mul(e, m10)), m22));
    const V var[3] = {hn::MulAdd(m00, m00, hn::MulAdd(m10, m10, hn::Mul(m20, m20))),
                      hn::MulAdd(m11, m11, hn::Mul(m21, m21)), hn::Mul(m22, m22)};
    HWY_ALIGN double sd[3][kMaxLanes];
    HWY_ALIGN double flag[kMaxLanes];
    for (int i = 0; i < 3; ++i) {
      // var > 0 and finite (an infinite variance fails var < ∞; NaN fails both).
      good = hn::And(good, hn::And(hn::Gt(var[i], zero), hn::Lt(var[i], hn::Set(d, HUGE_VAL))));
      hn::Store(hn::Sqrt(hn::IfThenElse(hn::Gt(var[i], zero), var[i], one)), d, sd[i]);
    }
    hn::Store(hn::IfThenElseZero(good, one), d, flag);
    const int m = count - q0 < N ? count - q0 : N;
    for (int l = 0; l < m; ++l) {
      const std::size_t q = static_cast<std::size_t>(q0 + l);
      ok[q] = flag[l] != 0.0 && visible[q] >= min_visible;
      for (int i = 0; i < 3; ++i) pos_std[3 * q + i] = sd[i][l];
    }
  }
}

const char* TargetName() { return hwy::TargetName(HWY_TARGET); }
int FloatLanes() { return static_cast<int>(hn::Lanes(hn::ScalableTag<float>())); }

}  // namespace HWY_NAMESPACE
}  // namespace paplan::kernels
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace paplan::kernels {

HWY_EXPORT(SamplePoses);
HWY_EXPORT(InformationCompacted);
HWY_EXPORT(FinishPoses);
HWY_EXPORT(TargetName);
HWY_EXPORT(FloatLanes);

KernelCamera MakeKernelCamera(const core::Camera& c) {
  return {static_cast<float>(c.fx),    static_cast<float>(c.fy),     static_cast<float>(c.cx),
          static_cast<float>(c.cy),    static_cast<float>(c.width),  static_cast<float>(c.height),
          static_cast<float>(c.z_min), static_cast<float>(c.z_max),
          static_cast<float>(c.exposure_s * c.exposure_s / 12.0), static_cast<float>(c.sigma_px * c.sigma_px)};
}

SamplingParams MakeSamplingParams(const core::Camera& c, const core::Vec3& origin) {
  SamplingParams p{};
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) p.R_BC[3 * r + k] = c.R_BC(r, k);
    p.t_BC[r] = c.t_BC[r];
    p.origin[r] = origin[r];
  }
  return p;
}

void FeatureBuffer::Assign(const std::vector<core::Vec3>& features, const core::Vec3& origin) {
  const std::size_t n = features.size();
  stride_ = (n + kFeaturePad - 1) / kFeaturePad * kFeaturePad + kFeaturePad;
  data_ = hwy::AllocateAligned<float>(3 * stride_);
  std::fill(data_.get(), data_.get() + 3 * stride_, 0.0f);
  for (std::size_t k = 0; k < n; ++k)
    for (int a = 0; a < 3; ++a) data_[static_cast<std::size_t>(a) * stride_ + k] = static_cast<float>(features[k][a] - origin[a]);
  count_ = static_cast<int>(n);
}

FeatureTable FeatureBuffer::table() const {
  return {data_.get(), data_.get() + stride_, data_.get() + 2 * stride_, count_};
}

SimdKernels SelectSimdKernels() {
  // Resolve the dispatch tables now, so that the pointers below are the chosen target's own
  // functions rather than the first-call trampolines.
  hwy::GetChosenTarget().Update(hwy::SupportedTargets());
  SimdKernels k;
  k.sample_poses = &HWY_DYNAMIC_DISPATCH(SamplePoses);
  k.information = &HWY_DYNAMIC_DISPATCH(InformationCompacted);
  k.finish = &HWY_DYNAMIC_DISPATCH(FinishPoses);
  k.target = HWY_DYNAMIC_DISPATCH(TargetName)();
  k.float_lanes = HWY_DYNAMIC_DISPATCH(FloatLanes)();
  return k;
}

}  // namespace paplan::kernels
#endif  // HWY_ONCE
