// Shared plumbing of the `paplan` subcommands: the exit-code contract of SPEC §9.
//
// A command returns 0 on success. Bad input is reported as UsageError (one line on stderr
// naming the field, exit code 2) before anything is written to stdout, so a failure never
// leaves partial output behind.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "paplan/core/status.h"
#include "paplan/core/types.h"
#include "paplan/kernels/perception_engine.h"
#include "paplan/scheduler/cost_evaluation.h"
#include "paplan/scheduler/planner.h"


namespace paplan::tools {

inline constexpr int kExitBadInput = 2;

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Throws UsageError carrying the status message unless ok.
void ThrowIfError(const core::Status& s);
template <typename T>
T ValueOrThrow(core::Expected<T> e) {
  ThrowIfError(e.status());
  return std::move(e).value();
}

// A double, or null for a non-finite value (null means +∞ in the output contract).
nlohmann::json NumberOrNull(double v);

// [x, y, z] and a row-major [[...], [...], [...]], as the input formats read them.
nlohmann::json JsonVector(const core::Vec3& v);
nlohmann::json JsonMatrix(const core::Mat3& m);

// The `paplan plan` output's "best" (SPEC §9: p0, v0, a0, pf, T, c_perc, c_speed, c_tot; null
// for +∞) and "counters" (the §8 counters, per-stage ms, overrun), shared by `plan`, `run` and
// the Python module.
nlohmann::json ChoiceJson(const scheduler::Choice& c);
nlohmann::json CountersJson(const scheduler::Counters& c);
// The whole `paplan plan` output of one frame: {"status": "ok"|"no_solution", "best", "counters",
// "backend"}.
nlohmann::json PlanJson(const scheduler::FrameResult& r, kernels::Backend backend);
// The step's FrameFaults: {"gap_s", "gap", "track_error_m", "track_error_mps", "off_track",
// "vio_lost", "depth_valid", "depth_blind", "starved"} and "reject_reason" when rejected.
nlohmann::json FaultsJson(const scheduler::FrameFaults& f);
// One receding-horizon step at time t (`paplan run`, Planner.step): PlanJson of the frame's
// search plus "t", "switched", "step" (new_plan | incumbent_kept | rebased | no_solution |
// goal_reached | braking | rejected | holding | holding_stop), "status" (ok whenever there is a
// verified trajectory to fly, else no_solution, goal_reached, rejected or holding), "faults"
// (FaultsJson; docs/safety.md, "Faults in flight"), "error" (the reason, when rejected) and
// "incumbent" (the trajectory being followed after the step, with its "t_start"; or null).
nlohmann::json StepJson(const scheduler::StepResult& r, const std::optional<scheduler::Incumbent>& incumbent, double t,
                        kernels::Backend backend);

// The `paplan cost` output: {"candidates": [{"c_perc", "c_speed", "samples": [{"t", "visible",
// "pos_std"}]}]} (SPEC §9; null for +∞ and for a degenerate pose), and one of its candidates.
nlohmann::json CandidateJson(const scheduler::CandidateCost& c);
nlohmann::json CostJson(const std::vector<scheduler::CandidateCost>& costs);

// The --backend flag: "" picks the fastest available (SPEC §9); a name that is not one of
// scalar/simd/cuda, or a backend that is not available here, is a UsageError naming --backend.
kernels::Backend ResolveBackend(const std::string& flag);

// Writes the document to stdout in one go, with a trailing newline.
void PrintJson(const nlohmann::json& j);

}  // namespace paplan::tools
