// `paplan plan FRAME.json [--threads N] [--backend B]`: one planning frame (SPEC §9).
#include <chrono>
#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "commands.h"
#include "paplan/core/frame.h"
#include "paplan/scheduler/planner_session.h"

namespace paplan::tools {

int RunPlan(const PlanOptions& opt) {
  const auto start = std::chrono::steady_clock::now();
  const kernels::Backend backend = ResolveBackend(opt.backend);
  core::Frame frame = ValueOrThrow(core::LoadFrame(opt.frame_path));
  if (opt.threads >= 0) frame.planner.threads = opt.threads;
  scheduler::PlannerSession session(frame.planner, backend);
  const scheduler::FrameResult r = ValueOrThrow(session.Plan(scheduler::FrameDataOf(frame), frame.depth, start));

  PrintJson(PlanJson(r, backend));
  return 0;
}

}  // namespace paplan::tools
