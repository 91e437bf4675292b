#include "paplan/core/candidate_batch.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <new>

#include "paplan/core/check.h"

namespace paplan::core {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace

const char* ToString(Stage stage) {
  switch (stage) {
    case Stage::kPending: return "pending";
    case Stage::kPruned: return "pruned";
    case Stage::kInfeasibleInput: return "infeasible_input";
    case Stage::kSpeedLimit: return "speed_limit";
    case Stage::kFloor: return "floor";
    case Stage::kTiltLimit: return "tilt_limit";
    case Stage::kCollision: return "collision";
    case Stage::kPerceptionDegenerate: return "perception_degenerate";
    case Stage::kEvaluated: return "evaluated";
    case Stage::kPerceptionCut: return "perception_cut";
    case Stage::kPadding: return "padding";
  }
  return "unknown";
}

void CandidateBatch::AlignedFree::operator()(void* p) const { std::free(p); }

template <typename T>
CandidateBatch::Buffer<T> CandidateBatch::Allocate(std::size_t count) {
  // aligned_alloc wants a size that is a multiple of the alignment.
  std::size_t bytes = std::max<std::size_t>(count * sizeof(T), kAlignment);
  bytes = (bytes + kAlignment - 1) / kAlignment * kAlignment;
  void* p = std::aligned_alloc(kAlignment, bytes);
  if (p == nullptr) throw std::bad_alloc();
  std::memset(p, 0, bytes);
  return Buffer<T>(static_cast<T*>(p));
}

CandidateBatch::CandidateBatch(const Vec3& goal, double yaw_hold_radius)
    : CandidateBatch(FaceGoal(goal, yaw_hold_radius)) {}

CandidateBatch::CandidateBatch(const YawPolicy& yaw) : yaw_(yaw) { Grow(kLaneMultiple); }

CandidateBatch::CandidateBatch(const CandidateBatch& o) : yaw_(o.yaw_) { *this = o; }

CandidateBatch& CandidateBatch::operator=(const CandidateBatch& o) {
  if (this == &o) return *this;
  yaw_ = o.yaw_;
  size_ = 0;
  stride_ = 0;
  Grow(static_cast<int>(o.stride_));
  size_ = o.size_;
  const std::size_t n = stride_;
  std::memcpy(doubles_.get(), o.doubles_.get(), n * kDoubleColumns * sizeof(double));
  std::memcpy(yaw_mode_.get(), o.yaw_mode_.get(), n * sizeof(YawMode));
  std::memcpy(hold_count_.get(), o.hold_count_.get(), n * sizeof(std::int32_t));
  std::memcpy(id_.get(), o.id_.get(), n * sizeof(std::uint64_t));
  std::memcpy(stage_.get(), o.stage_.get(), n * sizeof(Stage));
  return *this;
}

void CandidateBatch::Reset(const Vec3& goal, double yaw_hold_radius) { Reset(FaceGoal(goal, yaw_hold_radius)); }

void CandidateBatch::Reset(const YawPolicy& yaw) {
  yaw_ = yaw;
  FillPadding(0, size_);
  size_ = 0;
}

void CandidateBatch::Reserve(int capacity) {
  if (capacity > static_cast<int>(stride_)) Grow(capacity);
}

void CandidateBatch::Grow(int capacity) {
  const std::size_t new_stride = static_cast<std::size_t>(PaddedSize(std::max(capacity, kLaneMultiple)));
  Buffer<double> d = Allocate<double>(new_stride * kDoubleColumns);
  Buffer<YawMode> ym = Allocate<YawMode>(new_stride);
  Buffer<std::int32_t> hc = Allocate<std::int32_t>(new_stride);
  Buffer<std::uint64_t> id = Allocate<std::uint64_t>(new_stride);
  Buffer<Stage> st = Allocate<Stage>(new_stride);
  const std::size_t old = stride_;
  for (int c = 0; c < kDoubleColumns && old > 0; ++c)
    std::memcpy(d.get() + static_cast<std::size_t>(c) * new_stride, Column(c), old * sizeof(double));
  if (old > 0) {
    std::memcpy(ym.get(), yaw_mode_.get(), old * sizeof(YawMode));
    std::memcpy(hc.get(), hold_count_.get(), old * sizeof(std::int32_t));
    std::memcpy(id.get(), id_.get(), old * sizeof(std::uint64_t));
    std::memcpy(st.get(), stage_.get(), old * sizeof(Stage));
  }
  doubles_ = std::move(d);
  yaw_mode_ = std::move(ym);
  hold_count_ = std::move(hc);
  id_ = std::move(id);
  stage_ = std::move(st);
  stride_ = new_stride;
  FillPadding(static_cast<int>(old), static_cast<int>(new_stride));
}

void CandidateBatch::FillPadding(int from, int to) {
  // At rest at the origin, T = 1 s, yaw held at 0 over the whole duration: every kernel can
  // evaluate it (thrust = g, no normalisation of a zero vector), and nothing counts it.
  for (int i = from; i < to; ++i) {
    for (int c = 0; c < kDoubleColumns; ++c) Column(c)[i] = 0.0;
    Column(kT)[i] = 1.0;
    Column(kHoldBegin)[i] = 0.0;
    Column(kHoldEnd)[i] = 1.0;
    Column(kHoldCos)[i] = 1.0;
    Column(kCPerc)[i] = kInf;
    Column(kCSpeed)[i] = kInf;
    Column(kCTot)[i] = kInf;
    yaw_mode_[static_cast<std::size_t>(i)] = YawMode::kFaceGoal;
    hold_count_[static_cast<std::size_t>(i)] = 1;
    id_[static_cast<std::size_t>(i)] = 0;
    stage_[static_cast<std::size_t>(i)] = Stage::kPadding;
  }
}

double CandidateBatch::SpeedCost(const Trajectory& traj, const Vec3& goal) {
  const double T = traj.duration();
  return -((goal - traj.Position(0.0)).norm() - (goal - traj.Position(T)).norm()) / T;
}

int CandidateBatch::Add(const Vec3& p0, const Vec3& v0, const Vec3& a0, const Vec3& pf, double T,
                        const YawState& yaw0, std::uint64_t id, double yaw_end) {
  PAPLAN_DCHECK(T > 0.0);
  return Add(Trajectory::MinJerk(p0, v0, a0, pf, T), pf, yaw0, id, yaw_end);
}

int CandidateBatch::Add(const Trajectory& traj, const Vec3& pf, const YawState& yaw0, std::uint64_t id,
                        double yaw_end) {
  const double T = traj.duration();
  if (size_ + 1 > static_cast<int>(stride_)) Grow(2 * static_cast<int>(stride_));
  const int i = size_++;
  for (int axis = 0; axis < 3; ++axis) {
    for (int k = 0; k < Trajectory::kOrder; ++k) coeff(axis, k)[i] = traj.c(axis, k);
    Column(kPf + axis)[i] = pf[axis];
  }
  Column(kT)[i] = T;
  Column(kYaw0)[i] = yaw0.angle;
  Column(kYawEnd)[i] = yaw_end;
  const YawProfile yaw(traj, yaw_, yaw0, yaw_end);
  yaw_mode_[static_cast<std::size_t>(i)] = yaw.mode();
  const auto params = yaw.lane_params();
  for (int k = 0; k < kYawParams; ++k) Column(kYawParam + k)[i] = params[static_cast<std::size_t>(k)];
  const auto& holds = yaw.holds();
  PAPLAN_DCHECK(static_cast<int>(holds.size()) <= kMaxYawHolds);
  const int n = std::min(static_cast<int>(holds.size()), kMaxYawHolds);
  for (int h = 0; h < kMaxYawHolds; ++h) {
    // Unused hold slots are empty intervals that no sample time falls into.
    const bool used = h < n;
    Column(kHoldBegin + h)[i] = used ? holds[static_cast<std::size_t>(h)].begin : 1.0;
    Column(kHoldEnd + h)[i] = used ? holds[static_cast<std::size_t>(h)].end : 0.0;
    Column(kHoldCos + h)[i] = used ? std::cos(holds[static_cast<std::size_t>(h)].yaw) : 1.0;
    Column(kHoldSin + h)[i] = used ? std::sin(holds[static_cast<std::size_t>(h)].yaw) : 0.0;
  }
  hold_count_[static_cast<std::size_t>(i)] = n;
  id_[static_cast<std::size_t>(i)] = id;
  stage_[static_cast<std::size_t>(i)] = Stage::kPending;
  Column(kCPerc)[i] = kInf;
  Column(kCTot)[i] = kInf;
  // The same expression as the reference (kernels::SpeedCost).
  Column(kCSpeed)[i] = SpeedCost(traj, yaw_.goal);
  return i;
}

Vec3 CandidateBatch::p0(int lane) const {
  return Vec3(coeff(0, 0)[lane], coeff(1, 0)[lane], coeff(2, 0)[lane]);
}
Vec3 CandidateBatch::v0(int lane) const {
  return Vec3(coeff(0, 1)[lane], coeff(1, 1)[lane], coeff(2, 1)[lane]);
}
Vec3 CandidateBatch::a0(int lane) const {
  // c[2] = a0/2 was computed as 0.5 a0, so doubling it is exact.
  return 2.0 * Vec3(coeff(0, 2)[lane], coeff(1, 2)[lane], coeff(2, 2)[lane]);
}

Trajectory CandidateBatch::trajectory(int lane) const {
  PAPLAN_DCHECK(IsReal(lane));
  return Trajectory::MinJerk(p0(lane), v0(lane), a0(lane), end_point(lane),
                             T()[lane]);
}

YawProfile CandidateBatch::yaw_profile(int lane) const {
  return YawProfile(trajectory(lane), yaw_, yaw_start(lane), yaw_end()[lane]);
}

YawState CandidateBatch::yaw_start(int lane) const {
  if (yaw_mode()[lane] != YawMode::kAware) return YawState(yaw0()[lane]);
  // c[2] = ψ̈₀/2 was computed as 0.5 ψ̈₀, so doubling it is exact.
  return YawState(yaw0()[lane], yaw_param(1)[lane], 2.0 * yaw_param(2)[lane]);
}

void CandidateBatch::UpdateTotalCost(double k_perc) {
  double* tot = c_tot();
  for (int i = 0; i < size_; ++i) {
    const double cp = c_perc()[i];
    tot[i] = k_perc == 0.0 ? c_speed()[i] : k_perc * cp + c_speed()[i];
  }
}

int CandidateBatch::Count(Stage s) const {
  return static_cast<int>(std::count(stage_.get(), stage_.get() + size_, s));
}

}  // namespace paplan::core
