// `paplan demo`: the built-in scene. For now it evaluates one seeded candidate set in a
// textured corridor at four light levels and prints the one the perception-aware cost prefers
// at each; the scheduler issue widens it to the full planner.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "commands.h"
#include "paplan/core/candidate_sampler.h"
#include "paplan/core/config.h"
#include "paplan/core/feasibility.h"
#include "paplan/core/flatness.h"
#include "paplan/scheduler/cost_evaluation.h"

namespace paplan::tools {

namespace {

using core::Vec3;

// Features on the walls, floor and end of a corridor 12 m long and 4 m wide, seeded.
std::vector<Vec3> CorridorFeatures(unsigned long long seed) {
  std::mt19937_64 rng(seed);
  auto u = [&](double lo, double hi) { return lo + (hi - lo) * (static_cast<double>(rng() >> 11) * 0x1.0p-53); };
  std::vector<Vec3> f;
  for (int i = 0; i < 120; ++i) f.emplace_back(u(0.5, 12.0), (i % 2 ? 2.0 : -2.0), u(0.0, 3.0));  // walls
  for (int i = 0; i < 30; ++i) f.emplace_back(u(0.5, 12.0), u(-2.0, 2.0), 0.0);                 // floor
  for (int i = 0; i < 30; ++i) f.emplace_back(12.0, u(-2.0, 2.0), u(0.0, 3.0));                 // end wall
  return f;
}

}  // namespace

int RunDemo(const DemoOptions& opt) {
  core::CostScenario sc;
  sc.goal = Vec3(10.0, 0.0, 1.2);
  sc.features = CorridorFeatures(opt.seed);
  core::VehicleState state;
  state.p = Vec3(0.0, 0.0, 1.2);
  state.v = Vec3(1.0, 0.0, 0.0);
  state.R_WB = core::AttitudeFromAcceleration(state.a, 0.0);
  // The same seeded candidate set at every light level (SPEC §2 sampling, §10 ranges).
  core::CandidateSampler sampler(sc.camera, state, core::SamplingRange{}, opt.seed);
  constexpr int kCandidates = 400;
  const core::PlannerConfig limits;  // SPEC §10 thrust, body-rate and speed limits
  int rejected = 0;
  while (static_cast<int>(sc.candidates.size()) < kCandidates) {
    const core::CandidateSample s = sampler.Next();
    const core::Trajectory traj = sampler.Build(s);
    if (core::CheckInputFeasibility(traj, limits.limits) != core::InputFeasibility::kFeasible ||
        core::MaxSpeed(traj) > limits.v_max) {
      ++rejected;
      continue;
    }
    core::CandidateSpec c;
    c.p0 = state.p;
    c.v0 = state.v;
    c.pf = s.pf_W;
    c.T = s.T;
    sc.candidates.push_back(c);
  }

  const double k_perc = 100.0;
  std::printf("paplan demo: %d sampled candidates from (0, 0, 1.2) m at 1 m/s towards the goal (10, 0, 1.2) m,\n",
              kCandidates);
  std::printf("%zu features in a 12 m x 4 m corridor, camera 640x480 f=386 px, sigma_n = 3 px, k_perc = %.0f.\n",
              sc.features.size(), k_perc);
  std::printf("%d more were rejected by the input-feasibility and speed-limit checks. No collision check\n"
              "yet: this evaluates the perception and speed costs only.\n\n", rejected);
  std::printf("%-18s | %7s %7s %6s | %9s %9s | %10s %8s %8s\n", "light (exposure)", "end x", "end y", "T [s]",
              "speed m/s", "max |w|", "c_perc [m]", "c_speed", "c_tot");
  for (const auto& [name, exposure] : {std::pair<const char*, double>{"sunny (0.05 ms)", 0.05e-3},
                                       {"cloudy (0.5 ms)", 0.5e-3},
                                       {"indoor (8 ms)", 8e-3},
                                       {"dark (20 ms)", 20e-3}}) {
    sc.camera.exposure_s = exposure;
    const auto costs = scheduler::EvaluateCostScenario(sc);
    std::size_t best = 0;
    double best_tot = kernels::kInfiniteCost;
    for (std::size_t i = 0; i < costs.size(); ++i) {
      const double tot = kernels::TotalCost(k_perc, costs[i].c_perc, costs[i].c_speed);
      if (tot < best_tot) {
        best_tot = tot;
        best = i;
      }
    }
    const auto& c = sc.candidates[best];
    const core::Trajectory traj = scheduler::BuildTrajectory(c);
    const core::YawProfile yaw = scheduler::BuildYaw(c, traj, sc.goal, sc.yaw_hold_radius);
    double max_rate = 0.0;
    for (int k = 0; k <= 100; ++k)
      max_rate = std::max(max_rate, core::EvaluateFlat(traj, yaw, c.T * k / 100.0).omega.norm());
    std::printf("%-18s | %7.2f %7.2f %6.2f | %9.2f %9.2f | %10.5f %+8.3f %+8.3f\n", name, c.pf.x(), c.pf.y(), c.T,
                (c.pf - c.p0).norm() / c.T, max_rate, costs[best].c_perc, costs[best].c_speed, best_tot);
  }
  std::printf("\nLonger exposures blur fast image motion, which raises the predicted VIO position\n"
              "uncertainty (paper Section III): the choice trades speed for a lower c_perc.\n");
  return 0;
}

}  // namespace paplan::tools
