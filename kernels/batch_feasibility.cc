// Batched SPEC §4 checks; see batch_feasibility.h for the contract and docs/kernels.md for the
// measurements. Compiled once per Highway target (foreach_target).
#include "paplan/kernels/batch_feasibility.h"

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "batch_feasibility.cc"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "paplan/core/types.h"

// Defined once: foreach_target re-includes this file per target.
#ifndef PAPLAN_KERNELS_BATCH_FEASIBILITY_VERDICTS_
#define PAPLAN_KERNELS_BATCH_FEASIBILITY_VERDICTS_
namespace paplan::kernels {
namespace verdict {
// Per-lane verdicts of the vector code.
inline constexpr std::int8_t kUnknown = -1;
inline constexpr std::int8_t kPass = 0;  // the check passes (feasible, under the limit, above the floor)
inline constexpr std::int8_t kFail = 1;  // the check fails (infeasible, or the scalar code's "indeterminable")
}  // namespace verdict
}  // namespace paplan::kernels
#endif

HWY_BEFORE_NAMESPACE();
namespace paplan::kernels {
namespace HWY_NAMESPACE {

namespace hn = hwy::HWY_NAMESPACE;
using D = hn::ScalableTag<double>;
using V = hn::Vec<D>;
using M = hn::Mask<D>;

// Section-test outcomes, in the scalar CheckSection's terms.
enum Code : int { kFeasible = 0, kInfeasible, kIndeterminable, kBisect, kAmbiguous };

HWY_INLINE V Horner(D d, const V* c, int n, V t) {
  V r = c[n - 1];
  for (int k = n - 2; k >= 0; --k) r = hn::MulAdd(r, t, c[k]);
  (void)d;
  return r;
}

// "x < y" decided with margin m: clearly true, clearly false, or neither.
struct Cmp {
  M yes, no;
};
HWY_INLINE Cmp Less(V x, V y, V m) { return {hn::Lt(x, hn::Sub(y, m)), hn::Gt(x, hn::Add(y, m))}; }

// Bernstein control points on s ∈ [0, 1] of Σ c_k s^k (degree n ≤ 8), then `levels` halvings
// by de Casteljau; returns the max (upper) or min (lower) over all control points.
HWY_INLINE V BernsteinBound(D d, const V* c, int n, int levels, bool upper) {
  // b_i = Σ_{k ≤ i} C(i, k)/C(n, k) c_k.
  double binom[9][9] = {};
  for (int i = 0; i <= 8; ++i) {
    binom[i][0] = 1.0;
    for (int k = 1; k <= i; ++k) binom[i][k] = binom[i - 1][k - 1] + (k <= i - 1 ? binom[i - 1][k] : 0.0);
  }
  V b[9];
  for (int i = 0; i <= n; ++i) {
    V s = hn::Zero(d);
    for (int k = 0; k <= i; ++k) s = hn::MulAdd(hn::Set(d, binom[i][k] / binom[n][k]), c[k], s);
    b[i] = s;
  }
  // Pieces after subdivision, each with n + 1 control points.
  V pieces[4][9];
  int count = 1;
  for (int i = 0; i <= n; ++i) pieces[0][i] = b[i];
  const V half = hn::Set(d, 0.5);
  for (int l = 0; l < levels; ++l) {
    for (int p = count - 1; p >= 0; --p) {
      V w[9];
      for (int i = 0; i <= n; ++i) w[i] = pieces[p][i];
      V left[9], right[9];
      for (int r = 0; r <= n; ++r) {
        left[r] = w[0];
        right[n - r] = w[n - r];
        for (int i = 0; i < n - r; ++i) w[i] = hn::Mul(half, hn::Add(w[i], w[i + 1]));
      }
      for (int i = 0; i <= n; ++i) {
        pieces[2 * p][i] = left[i];
        pieces[2 * p + 1][i] = right[i];
      }
    }
    count *= 2;
  }
  V r = pieces[0][0];
  for (int p = 0; p < count; ++p)
    for (int i = 0; i <= n; ++i) r = upper ? hn::Max(r, pieces[p][i]) : hn::Min(r, pieces[p][i]);
  return r;
}

// Extremes over [t1, t2] of a polynomial (n coefficients) whose derivative is quadratic or
// linear (dn = 3 or 2 coefficients), from its values at the ends and at the derivative's real
// roots in [t1, t2] (closed form).
HWY_INLINE void Range(D d, const V* p, int n, const V* dp, int dn, V t1, V t2, V* lo, V* hi) {
  const V a = Horner(d, p, n, t1), b = Horner(d, p, n, t2);
  *lo = hn::Min(a, b);
  *hi = hn::Max(a, b);
  const V zero = hn::Zero(d);
  V roots[2];
  M valid[2];
  if (dn == 3) {
    const V c0 = dp[0], c1 = dp[1], c2 = dp[2];
    const M quad = hn::Ne(c2, zero);
    const V disc = hn::NegMulAdd(hn::Mul(hn::Set(d, 4.0), c2), c0, hn::Mul(c1, c1));
    const V sq = hn::Sqrt(hn::Max(disc, zero));
    // q = −(c1 + sign(c1) √disc)/2: the roots q/c2 and c0/q without cancellation.
    const V q = hn::Mul(hn::Set(d, -0.5), hn::Add(c1, hn::CopySign(sq, c1)));
    const M has = hn::And(quad, hn::Ge(disc, zero));
    const M qnz = hn::Ne(q, zero);
    roots[0] = hn::Div(q, hn::IfThenElse(quad, c2, hn::Set(d, 1.0)));
    roots[1] = hn::Div(c0, hn::IfThenElse(qnz, q, hn::Set(d, 1.0)));
    valid[0] = has;
    valid[1] = hn::And(has, qnz);
    // c2 = 0: linear, root −c0/c1.
    const M lin = hn::And(hn::Not(quad), hn::Ne(c1, zero));
    roots[0] = hn::IfThenElse(lin, hn::Div(hn::Neg(c0), hn::IfThenElse(lin, c1, hn::Set(d, 1.0))), roots[0]);
    valid[0] = hn::Or(valid[0], lin);
  } else {
    const M lin = hn::Ne(dp[1], zero);
    roots[0] = hn::Div(hn::Neg(dp[0]), hn::IfThenElse(lin, dp[1], hn::Set(d, 1.0)));
    valid[0] = lin;
    roots[1] = zero;
    valid[1] = hn::Not(hn::Eq(zero, zero));
  }
  for (int r = 0; r < 2; ++r) {
    const M in = hn::And(valid[r], hn::And(hn::Ge(roots[r], t1), hn::Le(roots[r], t2)));
    const V v = Horner(d, p, n, hn::IfThenElse(in, roots[r], t1));
    *lo = hn::IfThenElse(in, hn::Min(*lo, v), *lo);
    *hi = hn::IfThenElse(in, hn::Max(*hi, v), *hi);
  }
}

struct Axes {
  // User-provided, so that it is compiled for this target: gcc's implicit constructor lacks
  // HWY_BEFORE_NAMESPACE's target options and cannot inline the vectors' (aarch64 NEON).
  HWY_INLINE Axes() {}
  V acc[3][4], jerk[3][3], snap[3][2];
};

// One section test of Mueller's recursion (core/feasibility.cc CheckSection) for all lanes,
// with margins: kAmbiguous where the scalar code's comparison could go either way.
HWY_INLINE V SectionCode(D d, const Axes& ax, const core::InputLimits& lim, V t1, V t2) {
  const V zero = hn::Zero(d), g = hn::Set(d, core::kGravity);
  const V fmin = hn::Set(d, lim.f_min), fmax = hn::Set(d, lim.f_max);
  const V mf = hn::Set(d, kDecisionMargin * lim.f_max);
  auto thrust = [&](V t) {
    V s = zero;
    for (int a = 0; a < 3; ++a) {
      V x = Horner(d, ax.acc[a], 4, t);
      if (a == 2) x = hn::Add(x, g);
      s = hn::MulAdd(x, x, s);
    }
    return hn::Sqrt(s);
  };
  // Endpoints: out of [f_min, f_max] means infeasible (the scalar code checks t1, then t2).
  M end_out = hn::Not(hn::Eq(zero, zero)), end_amb = end_out;
  for (V t : {t1, t2}) {
    const V f = thrust(t);
    const Cmp below = Less(f, fmin, mf), above = Less(fmax, f, mf);
    end_out = hn::Or(end_out, hn::Or(below.yes, above.yes));
    end_amb = hn::Or(end_amb, hn::Not(hn::And(below.no, above.no)));
  }
  const M too_short = hn::Lt(hn::Sub(t2, t1), hn::Set(d, lim.min_section_s));
  V flo2 = zero, fhi2 = zero, jhi2 = zero;
  for (int a = 0; a < 3; ++a) {
    V lo, hi, jlo, jhi;
    Range(d, ax.acc[a], 4, ax.jerk[a], 3, t1, t2, &lo, &hi);
    if (a == 2) {
      lo = hn::Add(lo, g);
      hi = hn::Add(hi, g);
    }
    const V lo2 = hn::Mul(lo, lo), hi2 = hn::Mul(hi, hi);
    flo2 = hn::Add(flo2, hn::IfThenElseZero(hn::Gt(hn::Mul(lo, hi), zero), hn::Min(lo2, hi2)));
    fhi2 = hn::Add(fhi2, hn::Max(lo2, hi2));
    Range(d, ax.jerk[a], 3, ax.snap[a], 2, t1, t2, &jlo, &jhi);
    jhi2 = hn::Add(jhi2, hn::Max(hn::Mul(jlo, jlo), hn::Mul(jhi, jhi)));
  }
  const V flo = hn::Sqrt(flo2), fhi = hn::Sqrt(fhi2), jhi = hn::Sqrt(jhi2);
  const V wflo = hn::Mul(hn::Set(d, lim.w_max), flo);
  const V mj = hn::Mul(hn::Set(d, kDecisionMargin), hn::Max(hn::Max(jhi, wflo), hn::Set(d, 1e-300)));
  // Infeasible without bisecting: f̄ < f_min or f̲ > f_max.
  const Cmp hi_low = Less(fhi, fmin, mf), lo_high = Less(fmax, flo, mf);
  const M inf_yes = hn::Or(hi_low.yes, lo_high.yes), inf_no = hn::And(hi_low.no, lo_high.no);
  // Feasible: f̲ ≥ f_min, f̄ ≤ f_max and j̄ ≤ ω_max f̲.
  const Cmp lo_low = Less(flo, fmin, mf), hi_high = Less(fmax, fhi, mf), jerk_high = Less(wflo, jhi, mj);
  const M feas_yes = hn::And(lo_low.no, hn::And(hi_high.no, jerk_high.no));
  const M feas_no = hn::Or(lo_low.yes, hn::Or(hi_high.yes, jerk_high.yes));
  V code = hn::Set(d, kAmbiguous);
  code = hn::IfThenElse(feas_no, hn::Set(d, kBisect), code);
  code = hn::IfThenElse(feas_yes, hn::Set(d, kFeasible), code);
  code = hn::IfThenElse(inf_no, code, hn::Set(d, kAmbiguous));
  code = hn::IfThenElse(inf_yes, hn::Set(d, kInfeasible), code);
  code = hn::IfThenElse(too_short, hn::Set(d, kIndeterminable), code);
  code = hn::IfThenElse(end_amb, hn::Set(d, kAmbiguous), code);
  code = hn::IfThenElse(end_out, hn::Set(d, kInfeasible), code);
  return code;
}

// A bound check's per-lane verdict: kPass where `pass`, else kFail where `fail`, else kUnknown.
HWY_INLINE void StoreVerdict(D d, M pass, M fail, double* out) {
  hn::Store(hn::IfThenElse(pass, hn::Set(d, verdict::kPass),
                           hn::IfThenElse(fail, hn::Set(d, verdict::kFail), hn::Set(d, verdict::kUnknown))),
            d, out);
}

// Whether the polynomial (n coefficients in s = t/T) exceeds `above` (or, with below, falls
// under it) at one of the five witness times s = 0, 1/4, 1/2, 3/4, 1.
HWY_INLINE M Witness(D d, const V* p, int n, V level, bool below) {
  M m = hn::Not(hn::Eq(hn::Zero(d), hn::Zero(d)));
  for (double s : {0.0, 0.25, 0.5, 0.75, 1.0}) {
    const V v = Horner(d, p, n, hn::Set(d, s));
    m = hn::Or(m, below ? hn::Lt(v, level) : hn::Gt(v, level));
  }
  return m;
}

// The scalar recursion's verdict from the per-section codes (sections numbered heap-style:
// children of s are 2s + 1 and 2s + 2): kFeasible, kInfeasible, kIndeterminable or kAmbiguous.
int Walk(const double* codes, int lane, int stride, int s, int depth) {
  const int c = static_cast<int>(codes[s * stride + lane]);
  if (c != kBisect) return c;
  if (depth == kMaxSectionDepth) return kAmbiguous;
  const int a = Walk(codes, lane, stride, 2 * s + 1, depth + 1);
  if (a == kInfeasible) return a;
  const int b = Walk(codes, lane, stride, 2 * s + 2, depth + 1);
  if (b == kInfeasible) return b;
  if (a == kAmbiguous || b == kAmbiguous) return kAmbiguous;
  if (a == kIndeterminable || b == kIndeterminable) return kIndeterminable;
  return kFeasible;
}

void FeasibilityVerdicts(const core::CandidateBatch& batch, const FeasibilityLimits& lim, std::int8_t* speed,
                         std::int8_t* input, std::int8_t* tilt, std::int8_t* floor) {
  const D d;
  const int N = static_cast<int>(hn::Lanes(d));
  constexpr int kSections = (1 << (kMaxSectionDepth + 1)) - 1;
  constexpr int kMaxLanes = HWY_MAX_BYTES / sizeof(double);
  HWY_ALIGN double codes[kSections * kMaxLanes];
  HWY_ALIGN double lane_out[4][kMaxLanes] = {};
  const bool has_tilt = core::HasTiltLimit(lim.tilt_max);
  const double tan2 = has_tilt ? std::tan(lim.tilt_max) * std::tan(lim.tilt_max) : 0.0;
  const V zero = hn::Zero(d), one = hn::Set(d, 1.0);
  for (int i0 = 0; i0 < batch.padded_size(); i0 += N) {
    V c[3][6];
    for (int a = 0; a < 3; ++a)
      for (int k = 0; k < 6; ++k) c[a][k] = hn::Load(d, batch.coeff(a, k) + i0);
    const V T = hn::Load(d, batch.T() + i0);
    V Tp[9];  // T^m
    Tp[0] = one;
    for (int m = 1; m <= 8; ++m) Tp[m] = hn::Mul(Tp[m - 1], T);

    // Speed: q(t) = ‖ṡ‖², degree 8, in s = t/T.
    V q[9];
    for (V& x : q) x = zero;
    for (int a = 0; a < 3; ++a) {
      V v[5];
      for (int k = 0; k < 5; ++k) v[k] = hn::Mul(hn::Set(d, k + 1.0), c[a][k + 1]);
      for (int i = 0; i < 5; ++i)
        for (int j = 0; j < 5; ++j) q[i + j] = hn::MulAdd(v[i], v[j], q[i + j]);
    }
    for (int m = 0; m <= 8; ++m) q[m] = hn::Mul(q[m], Tp[m]);
    const V vmax2 = hn::Set(d, lim.v_max * lim.v_max);
    const V ms = hn::Set(d, kDecisionMargin * lim.v_max * lim.v_max);
    StoreVerdict(d, hn::Lt(BernsteinBound(d, q, 8, 2, true), hn::Sub(vmax2, ms)),
                 Witness(d, q, 9, hn::Add(vmax2, ms), false), lane_out[0]);

    // Floor: z(t) ≥ z_floor, degree 5.
    if (lim.has_floor) {
      V z[6];
      for (int k = 0; k < 6; ++k) z[k] = hn::Mul(c[2][k], Tp[k]);
      const V zf = hn::Set(d, lim.z_floor);
      const V mz = hn::Set(d, kDecisionMargin * (lim.z_floor < 0 ? -lim.z_floor : lim.z_floor) + kDecisionMargin);
      StoreVerdict(d, hn::Gt(BernsteinBound(d, z, 5, 2, false), hn::Add(zf, mz)),
                   Witness(d, z, 6, hn::Sub(zf, mz), true), lane_out[2]);
    }

    Axes ax;
    for (int a = 0; a < 3; ++a) {
      for (int k = 0; k < 4; ++k) ax.acc[a][k] = hn::Mul(hn::Set(d, (k + 1.0) * (k + 2.0)), c[a][k + 2]);
      for (int k = 0; k < 3; ++k) ax.jerk[a][k] = hn::Mul(hn::Set(d, k + 1.0), ax.acc[a][k + 1]);
      for (int k = 0; k < 2; ++k) ax.snap[a][k] = hn::Mul(hn::Set(d, k + 1.0), ax.jerk[a][k + 1]);
    }

    // Tilt: e(t) = a_x² + a_y² − k (a_z + g)², degree 6, in s = t/T, and a_z(0) + g > 0.
    if (has_tilt) {
      V fz[4];
      for (int k = 0; k < 4; ++k) fz[k] = ax.acc[2][k];
      fz[0] = hn::Add(fz[0], hn::Set(d, core::kGravity));
      V e[7];
      for (V& x : e) x = zero;
      const V negk = hn::Set(d, -tan2);
      for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) {
          e[i + j] = hn::MulAdd(ax.acc[0][i], ax.acc[0][j], e[i + j]);
          e[i + j] = hn::MulAdd(ax.acc[1][i], ax.acc[1][j], e[i + j]);
          e[i + j] = hn::MulAdd(hn::Mul(negk, fz[i]), fz[j], e[i + j]);
        }
      for (int m = 0; m <= 6; ++m) e[m] = hn::Mul(e[m], Tp[m]);
      const V me = hn::Set(d, kDecisionMargin * (1.0 + tan2) * lim.input.f_max * lim.input.f_max);
      const V mz = hn::Set(d, kDecisionMargin * lim.input.f_max);
      const M up = hn::Gt(fz[0], mz), down = hn::Lt(fz[0], hn::Neg(mz));
      StoreVerdict(d, hn::And(up, hn::Lt(BernsteinBound(d, e, 6, 2, true), hn::Neg(me))),
                   hn::Or(down, Witness(d, e, 7, me, false)), lane_out[3]);
    }

    // Input feasibility: the recursion's sections, level by level while some lane bisects.
    HWY_ALIGN double t1s[kSections * kMaxLanes], t2s[kSections * kMaxLanes];
    hn::Store(zero, d, t1s);
    hn::Store(T, d, t2s);
    int level_begin = 0, level_size = 1;
    for (int depth = 0; depth <= kMaxSectionDepth; ++depth) {
      bool any_bisect = false;
      for (int s = level_begin; s < level_begin + level_size; ++s) {
        const V code = SectionCode(d, ax, lim.input, hn::Load(d, t1s + s * N), hn::Load(d, t2s + s * N));
        hn::Store(code, d, codes + s * N);
        any_bisect = any_bisect || !hn::AllFalse(d, hn::Eq(code, hn::Set(d, kBisect)));
      }
      if (!any_bisect || depth == kMaxSectionDepth) break;
      // Children: [t1, mid] and [mid, t2] with mid = 0.5 (t1 + t2), as the scalar code.
      for (int s = level_begin; s < level_begin + level_size; ++s) {
        const V t1 = hn::Load(d, t1s + s * N), t2 = hn::Load(d, t2s + s * N);
        const V mid = hn::Mul(hn::Set(d, 0.5), hn::Add(t1, t2));
        hn::Store(t1, d, t1s + (2 * s + 1) * N);
        hn::Store(mid, d, t2s + (2 * s + 1) * N);
        hn::Store(mid, d, t1s + (2 * s + 2) * N);
        hn::Store(t2, d, t2s + (2 * s + 2) * N);
      }
      level_begin += level_size;
      level_size *= 2;
    }
    for (int l = 0; l < N; ++l) {
      const int i = i0 + l;
      speed[i] = static_cast<std::int8_t>(lane_out[0][l]);
      floor[i] = lim.has_floor ? static_cast<std::int8_t>(lane_out[2][l]) : verdict::kPass;
      tilt[i] = has_tilt ? static_cast<std::int8_t>(lane_out[3][l]) : verdict::kPass;
      // Sections below a decided one were never stored for this group: Walk stops before them.
      const int w = Walk(codes, l, N, 0, 0);
      input[i] = w == kFeasible ? verdict::kPass : w == kAmbiguous ? verdict::kUnknown : verdict::kFail;
    }
  }
}

}  // namespace HWY_NAMESPACE
}  // namespace paplan::kernels
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace paplan::kernels {

HWY_EXPORT(FeasibilityVerdicts);

namespace {
using VerdictsFn = void (*)(const core::CandidateBatch&, const FeasibilityLimits&, std::int8_t*, std::int8_t*,
                            std::int8_t*, std::int8_t*);
// Picked once per process (the chosen target cannot change while it runs).
VerdictsFn Verdicts() {
  static const VerdictsFn fn = [] {
    hwy::GetChosenTarget().Update(hwy::SupportedTargets());
    return &HWY_DYNAMIC_DISPATCH(FeasibilityVerdicts);
  }();
  return fn;
}
}  // namespace

void CheckFeasibilityBatch(core::CandidateBatch* batch, const FeasibilityLimits& lim, FeasibilityCounts* counts) {
  const std::size_t n = static_cast<std::size_t>(batch->padded_size());
  std::vector<std::int8_t> speed(n), input(n), tilt(n), floor(n);
  Verdicts()(*batch, lim, speed.data(), input.data(), tilt.data(), floor.data());
  const bool has_tilt = core::HasTiltLimit(lim.tilt_max);
  FeasibilityCounts c;
  for (int i = 0; i < batch->size(); ++i) {
    core::Stage& st = batch->stage()[i];
    if (st != core::Stage::kPending) continue;
    const std::size_t li = static_cast<std::size_t>(i);
    // The scalar order: speed limit, input feasibility, tilt, floor; each consulted only if needed.
    bool fast = speed[li] == verdict::kFail;
    if (speed[li] == verdict::kUnknown) {
      ++c.speed_scalar;
      fast = core::MaxSpeed(batch->trajectory(i)) > lim.v_max;
    } else {
      ++c.speed_vector;
    }
    if (fast) {
      st = core::Stage::kSpeedLimit;
      continue;
    }
    bool infeasible = input[li] == verdict::kFail;
    if (input[li] == verdict::kUnknown) {
      ++c.input_scalar;
      infeasible = core::CheckInputFeasibility(batch->trajectory(i), lim.input) != core::InputFeasibility::kFeasible;
    } else {
      ++c.input_vector;
    }
    if (infeasible) {
      st = core::Stage::kInfeasibleInput;
      continue;
    }
    if (has_tilt) {
      bool tilted = tilt[li] == verdict::kFail;
      if (tilt[li] == verdict::kUnknown) {
        ++c.tilt_scalar;
        tilted = !core::WithinTiltLimit(batch->trajectory(i), lim.tilt_max);
      } else {
        ++c.tilt_vector;
      }
      if (tilted) {
        st = core::Stage::kTiltLimit;
        continue;
      }
    }
    if (!lim.has_floor) continue;
    bool low = floor[li] == verdict::kFail;
    if (floor[li] == verdict::kUnknown) {
      ++c.floor_scalar;
      low = core::MinHeight(batch->trajectory(i)) < lim.z_floor;
    } else {
      ++c.floor_vector;
    }
    if (low) st = core::Stage::kFloor;
  }
  if (counts != nullptr) *counts = c;
}

}  // namespace paplan::kernels
#endif  // HWY_ONCE
