// Upper bounds on every input size and magnitude: part of the input contract (SPEC §9).
//
// Each bound is checked where the input is read, before anything is allocated or decoded, and
// a value outside it is bad input: one line naming the field, exit code 2. Inside the bounds
// every command finishes, and budget mode keeps its deadline (one candidate's work stays far
// below the 1 ms between deadline checks, SPEC §8). docs/decisions.md "Limits" gives the
// reason for each value.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

namespace paplan::core::limits {

// Images: camera.width / camera.height and the depth image (px). 1280 × 1024 holds every
// common depth sensor (D455: 1280 × 720) and keeps the per-frame Embree mesh build bounded.
inline constexpr long long kMaxImageWidth = 1280;
inline constexpr long long kMaxImageHeight = 1024;
// A depth file other than PNG (whose header is read first) may not exceed this many bytes
// before it is decoded: the largest image, 32-bit, uncompressed, plus headers.
inline constexpr std::uintmax_t kMaxDepthFileBytes =
    static_cast<std::uintmax_t>(kMaxImageWidth * kMaxImageHeight * 4) + (1u << 20);

// Input JSON files (FRAME.json, SCENARIO.json), bytes.
inline constexpr std::uintmax_t kMaxJsonBytes = 64ull << 20;
// Nesting of JSON arrays and objects; the formats need 4.
inline constexpr int kMaxJsonDepth = 32;

// Feature points (features[]) per frame or scenario.
inline constexpr std::size_t kMaxFeatures = 1000;
// Candidates of one `paplan cost` scenario, and planner.candidates (deterministic mode).
inline constexpr std::size_t kMaxCostCandidates = 1'000'000;
inline constexpr long long kMaxPlanCandidates = 1'000'000;
// Perception samples per candidate, N = ceil(T / sample_dt) (SPEC §6): T_max / sample_dt, and
// each cost candidate's T / sample_dt, may not exceed it. With kMaxFeatures this bounds one
// candidate's perception work at 200,000 feature-poses.
inline constexpr int kMaxSamplesPerCandidate = 200;
// Trajectory duration T and T_range (s).
inline constexpr double kMaxDuration = 60.0;
// Worker threads (planner.threads, --threads).
inline constexpr long long kMaxThreads = 256;
// Remembered depth frames (planner.memory_frames): each holds a copy of its image.
inline constexpr long long kMaxMemoryFrames = 64;
// Budget mode's planner.budget_ms (ms).
inline constexpr double kMaxBudgetMs = 60'000.0;

// Magnitudes, per component, world frame: positions (state.p, goal, features, p0, pf,
// z_floor) m; velocities (state.v, v0, v_max) m/s; accelerations (state.a, a0, f_max) m/s².
inline constexpr double kMaxPosition = 1e4;
inline constexpr double kMaxVelocity = 100.0;
inline constexpr double kMaxAcceleration = 1000.0;
// Depths and ranges (depth_range, camera.z_max, min_check_depth, invalid_depth_m,
// max_range_m), m. Depth pixels beyond it count as invalid.
inline constexpr double kMaxDepth = 1000.0;
// Planning radii (radius_true, radius_plan), m: the verification samples every radius/4.
inline constexpr double kMinRadius = 0.01;
inline constexpr double kMaxRadius = 10.0;
// Camera intrinsics (fx, fy, |cx|, |cy|) px, exposure_s s, sigma_px px, |t_BC| m.
inline constexpr double kMaxFocalPx = 1e5;
inline constexpr double kMaxExposureS = 1.0;
inline constexpr double kMaxSigmaPx = 1e3;
inline constexpr double kMaxMountOffset = 10.0;
// Other planner scalars: k_perc, w_max (rad/s), |yaw| (rad).
inline constexpr double kMaxKPerc = 1e6;
inline constexpr double kMaxBodyRate = 1e3;
inline constexpr double kMaxYaw = 1e3;

// SPEC §6's sample count N = max(1, ceil(T / Δt − 1e-9)) in double, saturated instead of
// overflowing, for checking a duration against kMaxSamplesPerCandidate.
inline double SampleCount(double T, double sample_dt) { return std::max(1.0, std::ceil(T / sample_dt - 1e-9)); }

}  // namespace paplan::core::limits
