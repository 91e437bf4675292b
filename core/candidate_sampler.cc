#include "paplan/core/candidate_sampler.h"

namespace paplan::core {

CandidateSampler::CandidateSampler(const Camera& camera, const VehicleState& state,
                                   const SamplingRange& range, std::uint64_t seed)
    : camera_(camera), state_(state), range_(range), rng_(seed) {}

double CandidateSampler::Uniform(double lo, double hi) {
  const double u01 = static_cast<double>(rng_() >> 11) * 0x1.0p-53;
  return lo + (hi - lo) * u01;
}

CandidateSample CandidateSampler::Next() {
  const double m = range_.edge_margin_px;
  CandidateSample s;
  const double u = Uniform(m, camera_.width - m);
  const double v = Uniform(m, camera_.height - m);
  const double d = Uniform(range_.depth_min, range_.depth_max);
  s.T = Uniform(range_.T_min, range_.T_max);
  s.pf_C = camera_.Deproject(u, v, d);
  s.pf_W = state_.p + state_.R_WB * (camera_.t_BC + camera_.R_BC * s.pf_C);
  return s;
}

Trajectory CandidateSampler::Build(const CandidateSample& s) const {
  return Trajectory::MinJerk(state_.p, state_.v, state_.a, s.pf_W, s.T);
}

}  // namespace paplan::core
