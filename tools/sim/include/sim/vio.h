// A visual-inertial odometry model that is a real estimator (docs/simulator.md, "The VIO model").
//
// It never reads the true pose. Its inputs are the feature observations of the camera
// (feature_sensor.h) and an IMU-like relative motion between frames (SimulateImu). Per frame:
//  1. Predict the body pose from the previous ESTIMATE and the IMU's relative motion, and its
//     covariance P⁻ = P + Q (Q from the IMU noise model).
//  2. Match the observed features with the landmarks of its own map (association is perfect).
//  3. Estimate the pose by weighted Gauss-Newton PnP (SolvePnp) started at the prediction, with
//     the prediction as a Gaussian prior (an iterated error-state Kalman update), and outlier
//     rejection. The weight of a feature is (Σ_b + J_X Σ_X J_Xᵀ)⁻¹: the blur covariance of
//     SPEC §6 evaluated with the estimator's OWN motion (its velocity and gyro rate, since it
//     does not know the true blur) plus its landmark's triangulation covariance Σ_X projected
//     into the image. The IMU prior is what keeps a real VIO from jumping with the pixel
//     noise; without it a vehicle at rest "moves" by centimetres from frame to frame and
//     triangulates its map on that fake baseline.
//  4. Append the observation, with the ESTIMATED camera pose, to the feature's track, and
//     triangulate the track (TriangulatePoint: linear least squares over the rays, then
//     weighted Gauss-Newton on the reprojection error, which gives Σ_X). A track enters the map
//     once its depth is known to max_depth_std_ratio: that is "enough parallax", measured in
//     the units that matter. The stereo pair of a frame is two rays whose noise is shared but
//     for the matching error; a landmark is triangulated again from all its views each time
//     the angle its camera centres subtend at it has grown by retriangulate_factor.
//  5. Forget the landmarks unseen for more than forget_after_frames frames: the map has no loop
//     closure, so a feature that comes back is a new landmark, triangulated from the poses of
//     now. Errors of the poses go into the map and back into the poses: the estimate drifts.
// With fewer than min_tracked PnP inliers the frame is "lost": the pose is the IMU prediction
// alone. After more than max_lost_frames lost frames in a row the VIO has failed; it says so
// (VioStatus::kFailed) and stays failed.
// Covariances: `covariance` is the filter's posterior over e = [δp_W; δθ_W]. `pos_std` is the
// features-only Σ_ξ = (Σ_k Jᵀ Σ_b⁻¹ J)⁻¹ over the PnP inliers at the estimate (the information
// form of SPEC §6, J = kernels::FeatureJacobian, ξ = [δt; δθ] the left perturbation of T_CW in
// the camera frame): √diag of its translation block, camera axes, m. That is SPEC §6's pos_std
// at one pose with the VIO's own landmarks, the paper's "standard deviation of the position
// estimation" (its eq. (perc_cost_def) at the current pose, N = 1).
// Frames: world W (the VIO's world is the true world at Initialize), body B, camera C (SPEC §1).
#pragma once

#include <map>
#include <vector>

#include "paplan/core/camera.h"
#include "paplan/core/flatness.h"
#include "sim/feature_sensor.h"
#include "sim/random.h"

namespace paplan::sim {

using core::Mat6;
using core::Vec6;

// --- the IMU model ------------------------------------------------------------------------

// The relative motion between two frames as an IMU pre-integration would give it, with the
// velocity and acceleration estimates a VIO filter keeps (all in the body frame).
struct ImuMeasurement {
  Mat3 delta_R = Mat3::Identity();     // R_WB(prev)ᵀ R_WB(now)
  Vec3 delta_p = Vec3::Zero();         // R_WB(prev)ᵀ (t_WB(now) − t_WB(prev)), m
  Vec3 velocity_B = Vec3::Zero();      // R_WB(now)ᵀ v, m/s
  Vec3 acceleration_B = Vec3::Zero();  // R_WB(now)ᵀ a (kinematic), m/s²
  Vec3 omega_B = Vec3::Zero();         // gyro, rad/s
};

// Per-frame white noise on each quantity (standard deviations). The velocity and acceleration
// estimates are noiseless by default: the planner starts every trajectory from them, so white
// noise there would be injected into the flown motion at every frame (a real flight
// controller's feedback smooths that out; our vehicle tracks perfectly).
struct ImuNoise {
  double rotation_rad = 5e-4;
  double translation_m = 2e-3;
  double velocity_m_s = 0.0;
  double acceleration_m_s2 = 0.0;
  double omega_rad_s = 0.005;
};

ImuMeasurement SimulateImu(const core::FlatState& prev, const core::FlatState& now, const ImuNoise& noise, Rng& rng);

// --- PnP and triangulation ------------------------------------------------------------------

struct PnpOptions {
  int iterations = 10;
  double outlier_chi2 = 9.21;  // gate on rᵀ W r (χ², 2 dof, 99 %)
  int rejection_rounds = 2;
  int min_points = 6;
};

// The starting pose of PnP and, optionally, a Gaussian prior on it: the information (inverse
// covariance) over the body-pose error e = [δp_W; δθ_W], p ← p + δp, R_WB ← Exp(δθ) R_WB.
// Zero information (the default) is plain PnP.
struct PosePrior {
  Mat3 R_WB = Mat3::Identity();
  Vec3 p_WB = Vec3::Zero();
  Mat6 information = Mat6::Zero();
};

struct PnpResult {
  bool ok = false;  // converged with at least min_points inliers and a positive definite information
  Mat3 R_WB = Mat3::Identity();
  Vec3 p_WB = Vec3::Zero();
  Mat6 covariance = Mat6::Zero();  // (Σ Jᵀ W J + prior information)⁻¹ over e
  int inliers = 0;
  std::vector<char> inlier;
  int iterations = 0;
};

// Weighted Gauss-Newton PnP of the BODY pose seen through cam (its R_BC, t_BC):
// minimises Σ_k (b̂_k − π(P'_k))ᵀ W_k (b̂_k − π(P'_k)) + eᵀ Λ_prior e over the landmarks
// points_W, then rejects the observations beyond outlier_chi2 and solves again.
// information[k] = W_k (px⁻²).
PnpResult SolvePnp(const core::Camera& cam, const std::vector<Vec3>& points_W, const std::vector<Vec2>& uv,
                   const std::vector<Eigen::Matrix2d>& information, const PosePrior& start,
                   const PnpOptions& options = PnpOptions());

// (Σ_k J_ξᵀ W_k J_ξ)⁻¹ over the points with inlier[k], at the body pose (R_WB, p_WB): the
// SPEC §6 covariance, ξ = [δt; δθ] in the camera frame. False when it is not positive definite.
bool FeatureCovariance(const core::Camera& cam, const Mat3& R_WB, const Vec3& p_WB, const std::vector<Vec3>& points_W,
                       const std::vector<Eigen::Matrix2d>& information, const std::vector<char>& inlier, Mat6* cov);

// One view of a track: the left camera that saw it (world → camera), the measured pixel and
// its noise covariance, and optionally the right camera's pixel. The right pixel shares the
// left one's noise but for an independent matching error of stereo_sigma_px.
struct TriangulationView {
  Mat3 R_CW = Mat3::Identity();
  Vec3 t_CW = Vec3::Zero();
  Vec2 uv = Vec2::Zero();
  Eigen::Matrix2d cov = Eigen::Matrix2d::Identity();  // px²
  bool has_right = false;
  Vec2 uv_right = Vec2::Zero();
  double stereo_baseline_m = 0.0;  // right camera at +b along the left camera's x
  double stereo_sigma_px = 0.3;
};

struct Triangulation {
  bool ok = false;  // in front of every camera, with a positive definite information
  Vec3 X = Vec3::Zero();
  Mat3 covariance = Mat3::Zero();  // m²
  double depth_std_ratio = 0.0;    // σ along the last view's ray / distance
  double max_residual_px = 0.0;
};

// Linear least squares over the rays (the point nearest to all of them), refined by weighted
// Gauss-Newton on the reprojection errors. One view with a stereo pair is enough.
Triangulation TriangulatePoint(const core::Camera& cam, const std::vector<TriangulationView>& views,
                               int iterations = 6);

// --- the estimator --------------------------------------------------------------------------

enum class VioStatus { kTracking, kLost, kFailed };
const char* ToString(VioStatus s);

struct VioOptions {
  int min_tracked = 6;        // PnP inliers needed to track (SPEC §6 min_visible_features)
  int max_lost_frames = 3;    // consecutive lost frames tolerated before failing
  double max_depth_std_ratio = 0.1;  // a track enters the map when σ_depth/depth is below this
  double retriangulate_factor = 2.0;
  double retriangulate_max_parallax_rad = 0.35;
  int max_views = 12;         // views kept per track: the first and the latest ones
  int forget_after_frames = 3;
  double max_reprojection_px = 12.0;  // a triangulation with a larger residual is rejected
  PnpOptions pnp;
  double stereo_baseline_m = 0.095;   // the sensor's; 0: monocular
  double stereo_sigma_px = 0.3;       // the sensor's stereo matching error
  ImuNoise imu;                       // the filter's model of the IMU noise (SimulateImu's)

  Status Validate() const;
};

struct VioEstimate {
  double t = 0.0;
  VioStatus status = VioStatus::kTracking;
  Mat3 R_WB = Mat3::Identity();
  Vec3 p_WB = Vec3::Zero();
  Vec3 v_W = Vec3::Zero();
  Vec3 a_W = Vec3::Zero();
  Vec3 omega_B = Vec3::Zero();
  double yaw = 0.0;  // ψ of R_WB (SPEC §3, core::YawOfAttitude), rad: not the heading of body x
  int observed = 0;  // features in the frame
  int matched = 0;   // of which already in the map
  int tracked = 0;   // PnP inliers
  int map_size = 0;  // landmarks in the map after this frame
  Mat6 covariance = Mat6::Zero();  // the filter's posterior over e = [δp_W; δθ_W]
  bool has_pos_std = false;        // PnP succeeded with a positive definite feature information
  Vec3 pos_std = Vec3::Zero();     // √diag of (Σ J_ξᵀ Σ_b⁻¹ J_ξ)⁻¹'s translation block, m, camera axes
  double PosStdMean() const { return pos_std.mean(); }
};

class Vio {
 public:
  // camera: the VIO camera (intrinsics, mount, exposure and σ_n for the weights).
  Vio(const VioOptions& options, const core::Camera& camera);

  // The VIO starts from a known pose: it defines its world frame there.
  void Initialize(const Mat3& R_WB, const Vec3& p_WB);
  // An oracle for experiments, not a VIO (docs/simulator.md, "The VIO model"): landmark i enters
  // the map at points_W[i], exactly, when it is first observed, and is never re-triangulated, so
  // the estimate is pure localisation against a perfect map, with no drift through the map.
  // The points are in the world frame, which is the VIO's when it was initialised at the true
  // start pose. Empty (the default): the map is triangulated from the estimated poses.
  void SetKnownMap(std::vector<Vec3> points_W) { known_map_ = std::move(points_W); }
  VioEstimate Process(const FeatureFrame& frame, const ImuMeasurement& imu);

  // Fault injection (sim/faults.h, docs/fault_injection.md); never called without faults.
  // A re-localisation jump: the whole state (pose, map, tracks, the oracle map, covariances)
  // moves rigidly, rotated by yaw_rad about the current estimated position and then shifted by
  // dp_W; the VIO keeps tracking from the jumped pose against its jumped map. last() moves too.
  void Shift(const Vec3& dp_W, double yaw_rad);
  // A VIO that has failed and is re-initialising: the pose is the IMU prediction alone (status
  // kLost, no pos_std), the map is dropped, and the frame does not count towards
  // max_lost_frames (it never fails the VIO).
  VioEstimate DeadReckon(const FeatureFrame& frame, const ImuMeasurement& imu);
  // The next Process re-initialises from its IMU-predicted pose (the last estimate carried on):
  // it takes that pose as known (tracking, covariance 0, as the first frame after Initialize)
  // and starts a new map from that frame's features.
  void Restart();

  const VioEstimate& last() const { return last_; }
  // The map: every triangulated landmark (W, estimated), in landmark order.
  std::vector<Vec3> Landmarks() const;
  // The same with the id of each landmark (World::landmarks() index), for diagnostics.
  std::map<int, Vec3> MapById() const;

 private:
  // The frame's estimate from the filter's state (pose, covariance, velocity and acceleration
  // from the IMU), kept as last().
  VioEstimate Publish(VioEstimate est, const ImuMeasurement& imu);
  struct Track {
    std::vector<TriangulationView> views;
    double parallax = 0.0;  // largest angle a camera centre and the first one subtend at X
    bool mapped = false;
    Vec3 X = Vec3::Zero();
    Mat3 covariance = Mat3::Zero();
    double parallax_at_triangulation = 0.0;
    int last_seen = 0;
  };
  void UpdateTrack(Track* track, const FeatureObservation& obs, const Mat3& R_CW, const Vec3& t_CW,
                   const Eigen::Matrix2d& cov);
  bool Triangulate(const Track& track, Triangulation* t) const;

  VioOptions options_;
  core::Camera camera_;
  std::map<int, Track> tracks_;
  std::vector<Vec3> known_map_;
  Mat3 R_WB_ = Mat3::Identity();
  Vec3 p_WB_ = Vec3::Zero();
  Mat6 P_ = Mat6::Zero();  // posterior covariance of e
  int frame_ = 0;
  int lost_frames_ = 0;
  bool failed_ = false;
  bool first_frame_ = true;
  bool restart_ = false;  // Restart(): the next Process re-initialises
  VioEstimate last_;
};

}  // namespace paplan::sim
