// CandidateBatch: the unit of work of the scheduler, a structure-of-arrays batch of minimum-jerk
// candidates (SPEC §8).
//
// Layout promises (STYLE "Kernels"):
// - One column per scalar field, each column 64-byte aligned (kAlignment), every column of the
//   batch the same length padded_size(), a multiple of kLaneMultiple = 16: the widest lane count
//   (16 floats or 8 doubles in one AVX-512 register, and so any narrower ISA too).
// - Lanes [0, size()) are real candidates, in the order they were added; lanes [size(),
//   padded_size()) are padding. Padding lanes hold harmless valid values: a vehicle at rest at
//   the origin for T = 1 s with its yaw held at 0 (mode kFaceGoal, parameters 0), stage kPadding, costs +∞. A kernel may run
//   over every padding lane without a NaN or a division by zero; IsReal(i) (or i < size()) is
//   the mask.
// Columns (units SI, world frame W unless stated):
// - coeff(axis, k): ascending power-basis coefficients of the trajectory, s(t) = Σ_k c[k] t^k,
//   k = 0..5, axis 0 = x, 1 = y, 2 = z (as core::Trajectory); c[0] = p0, c[1] = v0, c[2] = a0/2.
// - T (s), pf (the end point s(T), m), yaw0 (the yaw held when the trajectory starts inside the
//   hold radius, or kAware's start, rad), yaw_end (kAware's end yaw as given, rad; NaN: none), id
//   (the caller's candidate index, used to break ties).
// - The yaw rule (SPEC §3, core/yaw_policy.h), resolved once per candidate on the scalar side by
//   core::YawProfile from the batch's YawPolicy: yaw_mode (the free yaw's core::YawMode),
//   yaw_param(k), k < kYawParams (its parameters, YawProfile::lane_params: the goal's x, y for
//   kFaceGoal), and hold_count ≤ kMaxYawHolds intervals [hold_begin(h), hold_end(h)] (s, closed)
//   in which the yaw is held at the angle whose cos/sin are hold_cos(h)/hold_sin(h). The batch
//   knows no mode: a vector sampler evaluates the free yaw of the lane's mode, then the holds.
// - stage: the per-lane stage/reason code (Stage); costs c_perc (m), c_speed (m/s), c_tot.
// Coefficients come from core::Trajectory::MinJerk, so trajectory(i) rebuilds the exact
// polynomial the lane holds (same inputs, same code, bit-identical coefficients).
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>

#include "paplan/core/flatness.h"
#include "paplan/core/trajectory.h"
#include "paplan/core/types.h"
#include "paplan/core/yaw_policy.h"

namespace paplan::core {

// Where a candidate stands. Every stage of SPEC §7 that can reject a candidate has its reason.
enum class Stage : std::uint8_t {
  kPending = 0,           // not rejected so far; the next stage may evaluate it
  kPruned,                // skipped: c_speed already reaches the best c_tot (SPEC §7)
  kInfeasibleInput,       // thrust or body-rate limits violated, or indeterminable (SPEC §4)
  kSpeedLimit,            // max ‖ṡ‖ > v_max (SPEC §4)
  kFloor,                 // z(t) < z_floor somewhere (SPEC §4)
  kTiltLimit,             // the thrust tilts more than tilt_max from vertical somewhere (core::WithinTiltLimit)
  kCollision,             // leaves the union of pyramids (SPEC §5)
  kPerceptionDegenerate,  // some sampled pose is degenerate, c_perc = +∞ (SPEC §6)
  kEvaluated,             // passed every stage; its costs are final
  kPerceptionCut,         // cut short in the perception cost: its lower bound cannot win (CostCut, perception_engine.h); counted as pruned
  kPadding,               // not a candidate: a padding lane
};
const char* ToString(Stage stage);

class CandidateBatch {
 public:
  static constexpr int kLaneMultiple = 16;
  static constexpr std::size_t kAlignment = 64;
  static constexpr int kMaxYawHolds = 6;  // a degree-10 distance polynomial has ≤ 10 roots

  // An empty batch facing `goal` with the given yaw hold radius (SPEC §3).
  explicit CandidateBatch(const Vec3& goal = Vec3::Zero(), double yaw_hold_radius = kDefaultYawHoldRadius);
  // An empty batch whose candidates yaw by `yaw` and whose c_speed is towards yaw.goal.
  explicit CandidateBatch(const YawPolicy& yaw);
  CandidateBatch(const CandidateBatch& other);
  CandidateBatch& operator=(const CandidateBatch& other);
  CandidateBatch(CandidateBatch&&) noexcept = default;
  CandidateBatch& operator=(CandidateBatch&&) noexcept = default;
  ~CandidateBatch() = default;

  // Drops every candidate (keeps the storage) and sets the frame's goal and hold radius.
  void Reset(const Vec3& goal, double yaw_hold_radius = kDefaultYawHoldRadius);
  // The same with any yaw policy; yaw.goal is the frame's goal.
  void Reset(const YawPolicy& yaw);
  // Makes room for `capacity` candidates without reallocating.
  void Reserve(int capacity);

  // Appends the min-jerk candidate from (p0, v0, a0) to rest at pf after T > 0 s, with stage
  // kPending and costs +∞ (c_speed is computed here: it is cheap and every stage needs it).
  // Under kAware the yaw starts at yaw0 (angle, rate and acceleration) and ends at rest at
  // yaw_end (YawProfile); the other modes read yaw0's angle alone. Returns its lane.
  int Add(const Vec3& p0, const Vec3& v0, const Vec3& a0, const Vec3& pf, double T, const YawState& yaw0,
          std::uint64_t id, double yaw_end = std::numeric_limits<double>::quiet_NaN());
  // The same for a candidate already built by Trajectory::MinJerk (the scheduler builds it first
  // to prune on its SpeedCost before paying for the rest).
  int Add(const Trajectory& traj, const Vec3& pf, const YawState& yaw0, std::uint64_t id,
          double yaw_end = std::numeric_limits<double>::quiet_NaN());
  // c_speed = −(‖g − s(0)‖ − ‖g − s(T)‖)/T (SPEC §7), exactly as Add computes it.
  static double SpeedCost(const Trajectory& traj, const Vec3& goal);
  // The lane's yaw0 as Add was given it: the angle; under kAware the rate and acceleration too
  // (ψ̇₀ = c[1], ψ̈₀ = 2 c[2] of its quintic, exactly), 0 under the other modes.
  YawState yaw_start(int lane) const;

  int size() const { return size_; }
  bool empty() const { return size_ == 0; }
  int padded_size() const { return PaddedSize(size_); }
  bool IsReal(int lane) const { return lane >= 0 && lane < size_; }
  static int PaddedSize(int n) { return (n + kLaneMultiple - 1) / kLaneMultiple * kLaneMultiple; }

  const Vec3& goal() const { return yaw_.goal; }
  double yaw_hold_radius() const { return yaw_.hold_radius; }
  const YawPolicy& yaw_policy() const { return yaw_; }

  // Columns; each pointer is 64-byte aligned and valid for padded_size() lanes.
  const double* coeff(int axis, int k) const { return Column(kCoeff + 6 * axis + k); }
  double* coeff(int axis, int k) { return Column(kCoeff + 6 * axis + k); }
  const double* T() const { return Column(kT); }
  const double* pf(int axis) const { return Column(kPf + axis); }
  const double* yaw0() const { return Column(kYaw0); }
  const double* yaw_end() const { return Column(kYawEnd); }
  const YawMode* yaw_mode() const { return yaw_mode_.get(); }
  const double* yaw_param(int k) const { return Column(kYawParam + k); }
  const double* hold_begin(int h) const { return Column(kHoldBegin + h); }
  const double* hold_end(int h) const { return Column(kHoldEnd + h); }
  const double* hold_cos(int h) const { return Column(kHoldCos + h); }
  const double* hold_sin(int h) const { return Column(kHoldSin + h); }
  const std::int32_t* hold_count() const { return hold_count_.get(); }
  const std::uint64_t* id() const { return id_.get(); }
  const Stage* stage() const { return stage_.get(); }
  Stage* stage() { return stage_.get(); }
  const double* c_perc() const { return Column(kCPerc); }
  double* c_perc() { return Column(kCPerc); }
  const double* c_speed() const { return Column(kCSpeed); }
  double* c_speed() { return Column(kCSpeed); }
  const double* c_tot() const { return Column(kCTot); }
  double* c_tot() { return Column(kCTot); }

  // The lane's trajectory and yaw profile, rebuilt exactly for the scalar stages.
  Trajectory trajectory(int lane) const;
  YawProfile yaw_profile(int lane) const;
  Vec3 p0(int lane) const;
  Vec3 v0(int lane) const;
  Vec3 a0(int lane) const;
  Vec3 end_point(int lane) const { return Vec3(pf(0)[lane], pf(1)[lane], pf(2)[lane]); }

  // c_tot = k_perc c_perc + c_speed (SPEC §7) for every real lane; padding lanes stay +∞.
  void UpdateTotalCost(double k_perc);
  // How many real lanes are at `stage`.
  int Count(Stage stage) const;

 private:
  enum DoubleColumn : int {
    kCoeff = 0,                          // 18 columns: axis-major, then k
    kT = kCoeff + 18,
    kPf = kT + 1,                        // 3
    kYaw0 = kPf + 3,
    kYawEnd = kYaw0 + 1,
    kYawParam = kYawEnd + 1,             // kYawParams
    kHoldBegin = kYawParam + kYawParams, // kMaxYawHolds each
    kHoldEnd = kHoldBegin + kMaxYawHolds,
    kHoldCos = kHoldEnd + kMaxYawHolds,
    kHoldSin = kHoldCos + kMaxYawHolds,
    kCPerc = kHoldSin + kMaxYawHolds,
    kCSpeed,
    kCTot,
    kDoubleColumns,
  };

  struct AlignedFree {
    void operator()(void* p) const;
  };
  template <typename T>
  using Buffer = std::unique_ptr<T[], AlignedFree>;
  template <typename T>
  static Buffer<T> Allocate(std::size_t count);

  const double* Column(int c) const { return doubles_.get() + static_cast<std::size_t>(c) * stride_; }
  double* Column(int c) { return doubles_.get() + static_cast<std::size_t>(c) * stride_; }
  void Grow(int capacity);
  void FillPadding(int from, int to);

  YawPolicy yaw_;
  int size_ = 0;
  std::size_t stride_ = 0;  // lanes allocated per column, a multiple of kLaneMultiple
  Buffer<double> doubles_;
  Buffer<YawMode> yaw_mode_;
  Buffer<std::int32_t> hold_count_;
  Buffer<std::uint64_t> id_;
  Buffer<Stage> stage_;
};

}  // namespace paplan::core
