// The float64 reference perception cost (SPEC §6, paper Section III). This is the oracle that
// every faster backend (SIMD, CUDA) is tested against; it is never deleted.
//
// Per sampled pose j (t_j = jT/N, j = 1..N, N = max(1, ceil(T/Δt − 1e-9))):
//   P'_k = R_CW (P_k − R_WB t_BC − t_WB), R_CW = (R_WB R_BC)ᵀ                 (feature_cam_pos)
//   visible: z_min < Z' < z_max and 0 ≤ u < width, 0 ≤ v < height (no occlusion test)
//   Ṗ' = −R_CB S(ω) R_BC P' − R_CB S(ω) t_BC − R_CW v   (the paper's R_CB S(ω) R_CB is a typo)
//   u̇ = fx (Ẋ'Z' − X'Ż')/Z'²,  v̇ = fy (Ẏ'Z' − Y'Ż')/Z'²                        (feature_speed)
//   σ∥² = t_exp² (u̇² + v̇²)/12,  Σ_b = σ_n² I + σ∥² b̄ b̄ᵀ                       (feature_cov)
//   J = ∂b/∂ξ (2×6, ξ = [translation; rotation])                           (jacobian_expanded)
//   Λ_j = Σ_k Jᵀ Σ_b⁻¹ J,  Σ_ξj = Λ_j⁻¹ (the weighted least-squares covariance)
//   c_perc = 1/(3N) Σ_j (√Σ(0,0) + √Σ(1,1) + √Σ(2,2)), +∞ if any pose is degenerate.
// A pose is degenerate when fewer than min_visible_features are visible or Λ_j is not positive
// definite. Units: metres for pos_std and c_perc, pixels for image quantities.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <vector>

#include "paplan/core/camera.h"
#include "paplan/core/config.h"
#include "paplan/core/flatness.h"
#include "paplan/core/trajectory.h"

namespace paplan::kernels {

using core::Mat3;
using core::Mat6;
using core::Vec2;
using core::Vec3;
using Mat26 = Eigen::Matrix<double, 2, 6>;

inline constexpr double kInfiniteCost = std::numeric_limits<double>::infinity();

// One sampled pose: everything the cost needs from SPEC §2–3.
struct PoseSample {
  double t = 0.0;
  Mat3 R_WB = Mat3::Identity();
  Vec3 t_WB = Vec3::Zero();
  Vec3 v_W = Vec3::Zero();      // world-frame velocity
  Vec3 omega_B = Vec3::Zero();  // body rates
};

// The pose sample (attitude, position, world velocity, body rates) of a flat state at time t.
PoseSample PoseSampleOf(const core::FlatState& s, double t);
// N = max(1, ceil(T/Δt − 1e-9)).
int PerceptionSampleCount(double T, double sample_dt);
// The N poses at t_j = jT/N, j = 1..N.
std::vector<PoseSample> SamplePoses(const core::Trajectory& traj, const core::YawProfile& yaw,
                                    double sample_dt);

// Feature k in the camera frame at a pose.
Vec3 FeatureInCamera(const PoseSample& pose, const core::Camera& cam, const Vec3& P_W);
// Ṗ' of a static world point.
Vec3 FeatureCameraVelocity(const PoseSample& pose, const core::Camera& cam, const Vec3& P_C);
// (u̇, v̇) in px/s from P' and Ṗ'.
Vec2 ImageVelocity(const core::Camera& cam, const Vec3& P_C, const Vec3& Pdot_C);
// Σ_b (px²) for an image velocity.
Eigen::Matrix2d BlurCovariance(const Vec2& image_velocity, double exposure_s, double sigma_px);
// ∂b/∂ξ with ∂P'/∂ξ = [I, −S(P')].
Mat26 FeatureJacobian(const core::Camera& cam, const Vec3& P_C);

struct SampleCost {
  double t = 0.0;
  int visible = 0;
  bool degenerate = true;
  Vec3 pos_std = Vec3::Constant(kInfiniteCost);  // √diag of Σ_ξ's translation block, m
};

// Λ_j for one pose; returns the visible count.
int InformationMatrix(const PoseSample& pose, const core::Camera& cam, const std::vector<Vec3>& features,
                      Mat6* info);
SampleCost EvaluatePose(const PoseSample& pose, const core::Camera& cam, const std::vector<Vec3>& features,
                        int min_visible_features);

struct PerceptionCost {
  double c_perc = kInfiniteCost;  // +∞ when any pose is degenerate
  bool degenerate = true;
  std::vector<SampleCost> samples;
};

PerceptionCost PerceptionCostReference(const std::vector<PoseSample>& poses, const core::Camera& cam,
                                       const std::vector<Vec3>& features, int min_visible_features);

// c_speed = −(‖g − s(0)‖ − ‖g − s(T)‖)/T (SPEC §7): minus the mean speed towards the goal.
double SpeedCost(const core::Trajectory& traj, const Vec3& goal);
// c_tot = k_perc c_perc + c_speed.
inline double TotalCost(double k_perc, double c_perc, double c_speed) {
  return k_perc == 0.0 ? c_speed : k_perc * c_perc + c_speed;
}

}  // namespace paplan::kernels
