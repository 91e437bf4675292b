// `paplan plan FRAME.json [--threads N] [--backend B]`: one planning frame (SPEC §9).
#include <chrono>
#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "commands.h"
#include "paplan/core/frame.h"
#include "paplan/scheduler/planner_session.h"

namespace paplan::tools {

static nlohmann::json ChoiceJson(const scheduler::Choice& c) {
  return nlohmann::json{{"p0", JsonVector(c.p0)},     {"v0", JsonVector(c.v0)},
                        {"a0", JsonVector(c.a0)},     {"pf", JsonVector(c.pf)},
                        {"T", c.T},                   {"c_perc", NumberOrNull(c.c_perc)},
                        {"c_speed", c.c_speed},       {"c_tot", NumberOrNull(c.c_tot)}};
}

static nlohmann::json CountersJson(const scheduler::Counters& c) {
  const scheduler::StageTimes& t = c.stage_ms;
  nlohmann::json j{{"generated", c.generated()}};
  for (int s = 0; s < scheduler::kStageCount; ++s)
    if (const char* name = scheduler::CounterName(static_cast<core::Stage>(s))) j[name] = c.Named(name);
  j.update(nlohmann::json{
      {"pyramids", c.pyramids},
      {"batches", c.batches},
      {"safety_net_rejections", c.safety_net_rejections},
      {"rescued", c.rescued},
      {"deadline_hit", c.deadline_hit},
      {"stage_ms",
       {{"setup", t.setup_ms},
        {"generate", t.generate_ms},
        {"prune", t.prune_ms},
        {"feasibility", t.feasibility_ms},
        {"collision", t.collision_ms},
        {"perception", t.perception_ms},
        {"select", t.select_ms},
        {"verifier_build", t.verifier_build_ms},
        {"verify", t.verify_ms},
        {"total", t.total_ms}}},
      {"overrun_ms", c.overrun_ms}});
  return j;
}

int RunPlan(const PlanOptions& opt) {
  const auto start = std::chrono::steady_clock::now();
  const kernels::Backend backend = ResolveBackend(opt.backend);
  core::Frame frame = ValueOrThrow(core::LoadFrame(opt.frame_path));
  if (opt.threads >= 0) frame.planner.threads = opt.threads;
  scheduler::PlannerSession session(frame.planner, backend);
  const scheduler::FrameResult r = ValueOrThrow(session.Plan(scheduler::FrameDataOf(frame), frame.depth, start));

  nlohmann::json out;
  out["status"] = r.best ? "ok" : "no_solution";
  out["best"] = r.best ? ChoiceJson(*r.best) : nlohmann::json(nullptr);
  out["counters"] = CountersJson(r.counters);
  out["backend"] = kernels::ToString(backend);
  PrintJson(out);
  return 0;
}

}  // namespace paplan::tools
