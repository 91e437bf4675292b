#include "paplan/core/candidate_sampler.h"

#include <cmath>

namespace paplan::core {

const char* ToString(SamplingAttitude attitude) {
  switch (attitude) {
    case SamplingAttitude::kBody: return "body";
    case SamplingAttitude::kLevel: return "level";
  }
  return "unknown";
}

bool ParseSamplingAttitude(std::string_view name, SamplingAttitude* attitude) {
  for (SamplingAttitude a : {SamplingAttitude::kBody, SamplingAttitude::kLevel}) {
    if (name == ToString(a)) {
      *attitude = a;
      return true;
    }
  }
  return false;
}

Mat3 LevelRotation(const Mat3& R) {
  return Eigen::AngleAxisd(std::atan2(R(1, 0), R(0, 0)), Vec3::UnitZ()).toRotationMatrix();
}

CandidateSampler::CandidateSampler(const Camera& camera, const VehicleState& state, const SamplingRange& range,
                                   std::uint64_t seed, double band_center_z)
    : camera_(camera),
      state_(state),
      range_(range),
      band_center_z_(band_center_z),
      R_sample_(range.attitude == SamplingAttitude::kLevel ? LevelRotation(state.R_WB) : state.R_WB),
      rng_(seed) {}

double CandidateSampler::Uniform(double lo, double hi) {
  const double u01 = static_cast<double>(rng_() >> 11) * 0x1.0p-53;
  return lo + (hi - lo) * u01;
}

CandidateSample CandidateSampler::Draw() {
  const double m = range_.edge_margin_px;
  CandidateSample s;
  const double u = Uniform(m, camera_.width - m);
  const double v = Uniform(m, camera_.height - m);
  const double d = Uniform(range_.depth_min, range_.depth_max);
  s.T = Uniform(range_.T_min, range_.T_max);
  s.pf_C = camera_.Deproject(u, v, d);
  s.pf_W = state_.p + R_sample_ * (camera_.t_BC + camera_.R_BC * s.pf_C);
  return s;
}

CandidateSample CandidateSampler::Next() {
  CandidateSample s = Draw();
  if (!(range_.altitude_band > 0.0)) return s;
  for (int k = 1; k < kMaxBandDraws && std::fabs(s.pf_W.z() - band_center_z_) > range_.altitude_band; ++k) s = Draw();
  return s;
}

Trajectory CandidateSampler::Build(const CandidateSample& s) const {
  return Trajectory::MinJerk(state_.p, state_.v, state_.a, s.pf_W, s.T);
}

}  // namespace paplan::core
