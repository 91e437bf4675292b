// `paplan verify FRAME.json --candidates N --seed S`: pyramid verdicts against Embree (SPEC §5, §9).
//
// N candidates are drawn as SPEC §2 says (seeded), mapped into the camera frame of the depth
// image, checked by the frame's pyramid set (no build budget: the verdict then depends on the
// seed only) and verified by the Embree depth mesh with the planning radius at spacing r/4:
//   both_free            pyramids free, Embree free within the tolerance max(1 cm, Z/f)
//   false_accept         pyramids free, Embree not (must be 0: exit code 1 otherwise)
//   conservative_reject  pyramids colliding, Embree free (strictly: no sample within r)
//   both_collide         pyramids colliding, Embree not free
//   max_violation_m      over the trajectories the pyramids accept, the largest amount by which
//                        a sample comes closer than r (hidden or out of view: r + distance)
// Conservativeness, both_free / (both_free + conservative_reject), goes to stderr.
#include <cstdio>
#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "commands.h"
#include "paplan/core/candidate_sampler.h"
#include "paplan/core/collision_checker.h"
#include "paplan/core/frame.h"
#include "paplan/kernels/depth_mesh.h"

namespace paplan::tools {

int RunVerify(const VerifyOptions& opt) {
  // SPEC §9's backend names are accepted; the collision check has one (float64) implementation.
  if (!opt.backend.empty() && opt.backend != "scalar" && opt.backend != "simd" && opt.backend != "cuda")
    throw UsageError("--backend: \"" + opt.backend + "\" is not one of scalar, simd, cuda");
  if (opt.candidates < 0) throw UsageError("--candidates: must be >= 0, got " + std::to_string(opt.candidates));
  const core::Frame frame = ValueOrThrow(core::LoadFrame(opt.frame_path));
  const core::PlannerConfig& pc = frame.planner;
  const int pixels = frame.depth.width() * frame.depth.height();
  if (frame.depth.invalid_count() == pixels)
    std::fprintf(stderr, "paplan: warning: depth: every pixel is invalid; the %s policy decides everything\n",
                 core::ToString(pc.depth.invalid));

  core::CollisionConfig cc;
  cc.pyramid.radius = pc.radius_plan;
  cc.pyramid.min_check_depth = pc.min_check_depth;
  cc.max_pyramids = 1 << 16;
  core::PyramidSet set(frame.depth, frame.camera, cc);
  set.SetCameraPose(frame.R_WC(), frame.t_WC());
  kernels::DepthMeshParams mp;
  mp.min_check_depth = pc.min_check_depth;
  auto mesh = kernels::DepthMesh::Build(frame.depth, frame.camera, mp);
  if (!mesh.ok()) throw std::runtime_error(mesh.status().message());

  core::CandidateSampler sampler(frame.camera, frame.state, pc.sampling, opt.seed);
  long long both_free = 0, false_accept = 0, conservative = 0, both_collide = 0;
  double max_violation = 0.0;
  const double r = pc.radius_plan;
  for (long long i = 0; i < opt.candidates; ++i) {
    const core::Trajectory traj_C =
        sampler.Build(sampler.Next()).Transformed(set.R_CW(), set.t_WC());
    const bool pyramids_free = set.Check(traj_C, static_cast<std::uint64_t>(i)).free;
    const kernels::TrajectoryCheck e = mesh.value()->CheckTrajectory(
        traj_C, r, r / 4.0, pyramids_free ? kernels::CheckMode::kFull : kernels::CheckMode::kVerdict);
    if (pyramids_free) {
      max_violation = std::max(max_violation, e.max_violation_m);
      if (e.free_within_tolerance()) ++both_free;
      else ++false_accept;
    } else {
      if (e.free) ++conservative;
      else ++both_collide;
    }
  }

  nlohmann::json out;
  out["trajectories"] = opt.candidates;
  out["both_free"] = both_free;
  out["false_accept"] = false_accept;
  out["conservative_reject"] = conservative;
  out["both_collide"] = both_collide;
  out["max_violation_m"] = max_violation;
  PrintJson(out);
  const long long embree_free = both_free + conservative;
  std::fprintf(stderr, "paplan: verify: %d pyramids; conservativeness %s (%lld of %lld Embree-free accepted)\n",
               set.size(), embree_free > 0 ? std::to_string(double(both_free) / embree_free).c_str() : "n/a",
               both_free, embree_free);
  return false_accept == 0 ? 0 : 1;
}

}  // namespace paplan::tools
