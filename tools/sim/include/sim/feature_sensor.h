// Feature observations of the VIO camera (docs/simulator.md, "Sensors").
//
// A landmark is observed when, at the TRUE camera pose, it lies in the depth range
// z_min < Z < z_max and inside the image (SPEC §6 visibility), faces the camera (its surface
// normal points towards the camera centre), and nothing occludes it (rtcOccluded1 from the
// camera centre to occlusion_margin_m short of the landmark).
// Its measured pixel is the true projection plus noise drawn from the blur covariance of the
// TRUE motion: Σ_b = σ_n² I + σ∥² b̄ b̄ᵀ with σ∥² = t_exp² |ḃ|²/12 and ḃ the true image velocity
// (kernels::BlurCovariance, kernels::ImageVelocity; paper eq. (feature_cov)).
// A feature whose blur streak t_exp |ḃ| exceeds max_blur_px is lost by the tracker, as KLT
// loses a smeared corner; max_blur_px = 0 keeps every feature.
// Stereo: the right camera sits stereo_baseline_m along the left camera's x axis. Both imagers
// of one rig expose together, so the right pixel carries the same blur and vibration noise as
// the left one plus an independent matching error of stereo_matching_sigma_px. Baseline 0
// turns stereo off.
// Data association is perfect: an observation carries the landmark's index in the world.
#pragma once

#include <vector>

#include "paplan/core/camera.h"
#include "paplan/core/flatness.h"
#include "paplan/kernels/perception_reference.h"
#include "sim/random.h"
#include "sim/world.h"

namespace paplan::sim {

struct FeatureSensorOptions {
  core::Camera camera;  // the VIO camera: SPEC §10 defaults, 640×480, f = 386, σ_n = 3 px
  double stereo_baseline_m = 0.095;         // D455
  double stereo_matching_sigma_px = 0.3;
  double max_blur_px = 20.0;
  double occlusion_margin_m = 0.01;

  Status Validate() const;
};

struct FeatureObservation {
  int id = -1;                    // landmark index in World::landmarks()
  Vec2 uv = Vec2::Zero();         // measured pixel, left camera
  Vec2 uv_true = Vec2::Zero();    // noiseless projection (for tests and diagnostics)
  bool has_right = false;
  Vec2 uv_right = Vec2::Zero();   // measured pixel, right camera
  double blur_px = 0.0;           // streak length t_exp |ḃ|, px
};

struct FeatureFrame {
  double t = 0.0;
  std::vector<FeatureObservation> observations;  // in landmark order
  int lost_to_blur = 0;                          // visible but smeared beyond max_blur_px
};

// The pose sample of a flat state at time t (kernels/perception_reference.h).
using kernels::PoseSampleOf;

// The observations at one true pose (R_WB, t_WB, world velocity, body rates).
FeatureFrame ObserveFeatures(const World& world, const FeatureSensorOptions& options,
                             const kernels::PoseSample& true_pose, Rng& rng);

}  // namespace paplan::sim
