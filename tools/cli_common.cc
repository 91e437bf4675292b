#include "cli_common.h"

#include <cmath>
#include <iostream>


namespace paplan::tools {

void ThrowIfError(const core::Status& s) {
  if (!s.ok()) throw UsageError(s.message());
}

nlohmann::json NumberOrNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json JsonVector(const core::Vec3& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

nlohmann::json JsonMatrix(const core::Mat3& m) {
  return {JsonVector(m.row(0).transpose()), JsonVector(m.row(1).transpose()), JsonVector(m.row(2).transpose())};
}

nlohmann::json ChoiceJson(const scheduler::Choice& c) {
  nlohmann::json j{{"p0", JsonVector(c.p0)},     {"v0", JsonVector(c.v0)},
                   {"a0", JsonVector(c.a0)},     {"pf", JsonVector(c.pf)},
                   {"T", c.T},                   {"c_perc", NumberOrNull(c.c_perc)},
                   {"c_speed", c.c_speed},       {"c_tot", NumberOrNull(c.c_tot)}};
  // yaw_mode aware: the yaw goes from yaw0 (angle, rate, acceleration) to rest at yaw_end
  // (docs/input_formats.md); the other rules' yaw follows from the trajectory and the goal, and
  // these keys are absent.
  if (std::isfinite(c.yaw_end)) {
    j["yaw0"] = c.yaw0.angle;
    j["yaw_rate0"] = c.yaw0.rate;
    j["yaw_acc0"] = c.yaw0.acceleration;
    j["yaw_end"] = c.yaw_end;
  }
  return j;
}

nlohmann::json CountersJson(const scheduler::Counters& c) {
  const scheduler::StageTimes& t = c.stage_ms;
  nlohmann::json j{{"generated", c.generated()}};
  for (int s = 0; s < scheduler::kStageCount; ++s)
    if (const char* name = scheduler::CounterName(static_cast<core::Stage>(s))) j[name] = c.Named(name);
  j.update(nlohmann::json{
      {"pyramids", c.pyramids},
      {"batches", c.batches},
      {"safety_net_rejections", c.safety_net_rejections},
      {"rescued", c.rescued},
      {"perception_cut", c.perception_cut()},
      {"tilt_limited", c.tilt_limited()},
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

nlohmann::json PlanJson(const scheduler::FrameResult& r, kernels::Backend backend) {
  nlohmann::json out;
  out["status"] = r.best ? "ok" : "no_solution";
  out["best"] = r.best ? ChoiceJson(*r.best) : nlohmann::json(nullptr);
  out["counters"] = CountersJson(r.counters);
  out["backend"] = kernels::ToString(backend);
  return out;
}

nlohmann::json FaultsJson(const scheduler::FrameFaults& f) {
  nlohmann::json j{{"gap_s", f.gap_s},
                   {"gap", f.gap},
                   {"track_error_m", f.track_error_m},
                   {"track_error_mps", f.track_error_mps},
                   {"off_track", f.off_track},
                   {"vio_lost", f.vio_lost},
                   {"depth_valid", f.depth_valid},
                   {"depth_blind", f.depth_blind},
                   {"starved", f.starved}};
  if (!f.reject_reason.empty()) j["reject_reason"] = f.reject_reason;
  return j;
}

nlohmann::json StepJson(const scheduler::StepResult& r, const std::optional<scheduler::Incumbent>& incumbent, double t,
                        kernels::Backend backend) {
  nlohmann::json out = PlanJson(r.frame, backend);
  const char* step = "no_solution";
  switch (r.status) {
    case scheduler::StepStatus::kOk:
      step = r.rebased ? "rebased" : r.switched ? "new_plan" : "incumbent_kept";
      break;
    case scheduler::StepStatus::kNoSolution: step = r.rebased ? "rebased" : "no_solution"; break;
    case scheduler::StepStatus::kGoalReached: step = "goal_reached"; break;
    case scheduler::StepStatus::kBraking: step = "braking"; break;
    case scheduler::StepStatus::kRejected: step = "rejected"; break;
    case scheduler::StepStatus::kHolding: step = r.switched ? "holding_stop" : "holding"; break;
  }
  out["t"] = t;
  // ok whenever there is a verified trajectory to fly: a new plan, the kept incumbent or a stop.
  const bool flying = r.status == scheduler::StepStatus::kOk || r.status == scheduler::StepStatus::kBraking;
  out["status"] = flying ? "ok" : scheduler::ToString(r.status);
  out["step"] = step;
  out["switched"] = r.switched;
  out["faults"] = FaultsJson(r.faults);
  if (r.status == scheduler::StepStatus::kRejected) {
    out["error"] = r.faults.reject_reason;
    out["best"] = nullptr;
  }
  if (incumbent) {
    nlohmann::json inc = ChoiceJson(incumbent->choice);
    inc["t_start"] = incumbent->t_start;
    out["incumbent"] = std::move(inc);
  } else {
    out["incumbent"] = nullptr;
  }
  return out;
}

nlohmann::json CandidateJson(const scheduler::CandidateCost& c) {
  nlohmann::json jc;
  jc["c_perc"] = NumberOrNull(c.c_perc);
  jc["c_speed"] = c.c_speed;
  jc["samples"] = nlohmann::json::array();
  for (const auto& s : c.samples) {
    nlohmann::json js;
    js["t"] = s.t;
    js["visible"] = s.visible;
    js["pos_std"] = s.degenerate ? nlohmann::json(nullptr)
                                 : nlohmann::json::array({s.pos_std.x(), s.pos_std.y(), s.pos_std.z()});
    jc["samples"].push_back(std::move(js));
  }
  return jc;
}

nlohmann::json CostJson(const std::vector<scheduler::CandidateCost>& costs) {
  nlohmann::json out;
  out["candidates"] = nlohmann::json::array();
  for (const auto& c : costs) out["candidates"].push_back(CandidateJson(c));
  return out;
}

kernels::Backend ResolveBackend(const std::string& flag) {
  kernels::Backend backend = kernels::FastestBackend();
  if (!flag.empty()) {
    const auto parsed = kernels::ParseBackend(flag);
    if (!parsed.ok()) throw UsageError("--backend: \"" + flag + "\" is not one of scalar, simd, cuda");
    backend = *parsed;
  }
  const core::Status available = kernels::CheckBackend(backend);
  if (!available.ok())
    throw UsageError(std::string("--backend ") + kernels::ToString(backend) + ": not available (" +
                     available.message() + ")");
  return backend;
}

void PrintJson(const nlohmann::json& j) {
  const std::string text = j.dump(2) + "\n";
  std::cout.write(text.data(), static_cast<std::streamsize>(text.size()));
  std::cout.flush();
}

}  // namespace paplan::tools
