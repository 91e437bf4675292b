#include "paplan/core/frame_candidates.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <random>

#include "paplan/core/yaw_policy.h"

namespace paplan::core {

void DrawCandidates(const DrawOrigin& origin, const PlannerConfig& config, std::uint64_t position_seed,
                    std::uint64_t yaw_seed, bool goal_batch, int n, CandidateDraw* out) {
  const Vec3& goal = origin.goal;
  CandidateSampler sampler(origin.camera, origin.state, config.sampling, position_seed, goal.z());
  const bool goal_in_reach = (goal - origin.state.p).norm() <= config.sampling.depth_max;
  const int n_goal = (goal_batch && goal_in_reach) ? std::min(config.goal_candidates, n) : 0;
  // (Seeded only under kAware: the other modes' batches pay nothing.)
  const bool aware = config.yaw_mode == YawMode::kAware;
  std::optional<std::mt19937_64> yaw_rng;
  if (aware) yaw_rng.emplace(yaw_seed);
  const double yaw_spread = config.k_perc > 0.0 ? config.yaw_spread : 0.0;
  std::uniform_real_distribution<double> spread(-yaw_spread, yaw_spread);
  for (int i = 0; i < n; ++i) {
    CandidateSample s = sampler.Next();
    if (i < n_goal) {
      s.pf_W = goal;
      s.T = n_goal == 1 ? config.sampling.T_min
                        : config.sampling.T_min + (config.sampling.T_max - config.sampling.T_min) * i / (n_goal - 1);
    }
    double yaw_end = std::numeric_limits<double>::quiet_NaN();
    if (aware) {
      const Vec3 d = goal - s.pf_W;
      // At the goal itself (the goal candidates) the yaw faces the goal from the start.
      const Vec3 e = d.head<2>().norm() > 1e-6 ? d : Vec3(goal - origin.state.p);
      yaw_end = AwareEndYaw(origin.yaw, std::atan2(e.y(), e.x()) + spread(*yaw_rng));
      // A turn larger than the yaw rate limit allows in T goes as far as it does (5 % under
      // the limit, from rest), towards that yaw: facing away from the goal (after a way out
      // turned round) the candidates turn back over the next replans instead of all failing
      // the limit.
      const double reach = 0.95 * config.yaw_rate_max * s.T / kYawBlendPeakRate;
      yaw_end = origin.yaw + std::clamp(yaw_end - origin.yaw, -reach, reach);
    }
    out[i] = CandidateDraw{s.pf_W, s.T, yaw_end};
  }
}

}  // namespace paplan::core
