// From the information matrix of one pose to its position standard deviations (SPEC §6), in
// float64. Shared by the SIMD backend (host) and the CUDA backend (device), hence PAPLAN_HD and
// no Eigen.
//
// Λ is given as its 21 upper entries (perception_kernels.h order) times σ_n² (the kernels leave
// σ_n⁻² out); `scale` = σ_n⁻² restores it. Σ_ξ = Λ⁻¹ and pos_std = √diag of its translation
// block. The Cholesky factorisation runs on the order [rotation; translation], so that the
// translation block of Λ⁻¹ is (L_tt L_ttᵀ)⁻¹ with L_tt the trailing 3×3 block of L: only a 3×3
// triangular inverse is needed. A non-positive (or NaN) pivot means Λ is not positive definite:
// the pose is degenerate, as for the reference's Eigen::LLT.
#pragma once

#include <cmath>

#include "paplan/kernels/perception_kernels.h"

namespace paplan::kernels {

// Returns false (degenerate) when Λ is not positive definite or a variance is not a positive
// finite number; otherwise writes pos_std (m).
PAPLAN_HD inline bool PositionStdFromInformation(const double* info21, double scale, double* pos_std) {
  // perm maps the factorisation order to ξ: rotation (3, 4, 5) first, then translation (0, 1, 2).
  const int perm[6] = {3, 4, 5, 0, 1, 2};
  double L[6][6];
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j <= i; ++j) {
      const int a = perm[i] < perm[j] ? perm[i] : perm[j];
      const int b = perm[i] < perm[j] ? perm[j] : perm[i];
      L[i][j] = scale * info21[InfoIndex(a, b)];
    }
  for (int j = 0; j < 6; ++j) {
    double d = L[j][j];
    for (int k = 0; k < j; ++k) d -= L[j][k] * L[j][k];
    if (!(d > 0.0)) return false;
    const double ljj = std::sqrt(d);
    L[j][j] = ljj;
    const double inv = 1.0 / ljj;
    for (int i = j + 1; i < 6; ++i) {
      double s = L[i][j];
      for (int k = 0; k < j; ++k) s -= L[i][k] * L[j][k];
      L[i][j] = s * inv;
    }
  }
  // M = L_tt⁻¹ (lower triangular); diag(Σ_tt)_c = Σ_r M(r, c)².
  const double a = L[3][3], b = L[4][3], c = L[4][4], d = L[5][3], e = L[5][4], f = L[5][5];
  const double m00 = 1.0 / a, m11 = 1.0 / c, m22 = 1.0 / f;
  const double m10 = -b * m00 * m11;
  const double m21 = -e * m11 * m22;
  const double m20 = -(d * m00 + e * m10) * m22;
  const double var[3] = {m00 * m00 + m10 * m10 + m20 * m20, m11 * m11 + m21 * m21, m22 * m22};
  for (int i = 0; i < 3; ++i) {
    if (!(var[i] > 0.0) || !std::isfinite(var[i])) return false;
    pos_std[i] = std::sqrt(var[i]);
  }
  return true;
}

}  // namespace paplan::kernels
