// `paplan demo`: the built-in scene. For now it evaluates a fan of candidates in a textured
// corridor at three light levels and prints which one the perception-aware cost prefers; the
// scheduler issue widens it to the full planner.
#include <cmath>
#include <cstdio>
#include <random>

#include "commands.h"
#include "paplan/core/config.h"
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
  const Vec3 p0(0.0, 0.0, 1.2), v0(1.0, 0.0, 0.0);
  // A fan of candidates: end points 1.5–4 m ahead, durations 1–4 s (the SPEC §10 ranges).
  for (double depth : {1.5, 2.5, 4.0})
    for (double lateral : {-1.0, 0.0, 1.0})
      for (double T : {1.0, 2.0, 4.0}) {
        core::CandidateSpec c;
        c.p0 = p0;
        c.v0 = v0;
        c.pf = Vec3(depth, lateral, 1.2);
        c.T = T;
        sc.candidates.push_back(c);
      }

  std::printf("paplan demo: %zu candidates from (0, 0, 1.2) m at 1 m/s towards the goal (10, 0, 1.2) m,\n",
              sc.candidates.size());
  std::printf("%zu features in a 12 m x 4 m corridor, camera 640x480 f=386 px, sigma_n = 3 px, k_perc = 100.\n\n",
              sc.features.size());
  const double k_perc = 100.0;
  std::printf("%-22s | %-9s %-9s %-9s %-9s | %s\n", "light (exposure)", "end x", "end y", "T [s]", "speed", "c_perc [m]  c_speed  c_tot");
  for (const auto& [name, exposure] : {std::pair<const char*, double>{"sunny (0.05 ms)", 0.05e-3},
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
    const double speed = (c.pf - c.p0).norm() / c.T;
    std::printf("%-22s | %-9.2f %-9.2f %-9.2f %-9.2f | %.5f     %+.3f   %+.3f\n", name, c.pf.x(), c.pf.y(), c.T, speed,
                costs[best].c_perc, costs[best].c_speed, best_tot);
  }
  std::printf("\nThe chosen candidate slows down as the exposure grows: motion blur raises the\n"
              "predicted VIO position uncertainty of fast trajectories (paper Section III).\n");
  return 0;
}

}  // namespace paplan::tools
