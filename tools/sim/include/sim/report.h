// The simulator's outputs (docs/simulator.md, "Metrics"): metrics.json, report.md with the
// paper-style comparison table, the per-frame records (records.h) and the figures (figures.h).
//
// metrics.json for one planner: {"world", "planner", "k_perc", "exposure_ms", "seed", ...,
// "faults" (the canonical spec, sim/faults.h; "" without faults),
// "runs": [per-run metrics], "summary": {mean_final_pos_error_m, mean_rms_pos_error_m, mean_pos_std_m,
// mean_angular_velocity_rad_s, mean_features_in_fov, mean_speed_m_s, vio_failures, collisions,
// goal_reached, ..., unplanned_frames, injected, runs, runs_in_means}}; each run and the summary
// hold "unplanned_frames" and "injected" ({class: frames at which it acted}). For several planners (`--compare`): "runs" holds every
// run with its "planner", "summary" maps each planner's name to its summary, and "planners"
// lists the single-planner documents. A NaN (no run to average) is written as null.
// report.md: the settings, the summary of each planner, and when a planner with k_perc = 0
// (the paper's "original", perception-agnostic RAPPIDS) and one with k_perc > 0 ("proposed")
// are both present, the table original | proposed | difference (%) beside the paper's
// difference for the same world.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/closed_loop.h"
#include "sim/figures.h"

namespace paplan::sim {

nlohmann::json ToJson(const PlanCounts& c);  // {"new_plan", "incumbent_kept", "braking", "no_solution", "other"}
nlohmann::json ToJson(const FaultCounts& c);  // {"depth_drop": frames, ..., "gust": frames} (wind is not counted)
nlohmann::json ToJson(const RunMetrics& m);
nlohmann::json ToJson(const SimSummary& s);
// One planner's document (see above).
nlohmann::json ToJson(const SimResult& r);
// The metrics.json document for one or several planners.
nlohmann::json MetricsDocument(const std::vector<SimResult>& results);

// v with `digits` decimals, "n/a" when it is not finite (the tables' number format).
std::string FormatFixed(double v, int digits);

// (proposed − original) / original in %, NaN when original is 0 or either is NaN.
double PercentDifference(double original, double proposed);

// The paper's table for a world ("indoor", "road", "forest"): its original and proposed values
// (NaN where the paper does not report one). False for other worlds.
struct PaperTable {
  double final_pos_error_m[2];
  double pos_std_m[2];
  double angular_velocity_rad_s[2];
  double features_in_fov[2];
  double speed_m_s[2];
  int vio_failures[2];
  int runs;
};
bool PaperResults(const std::string& world, PaperTable* out);

// report.md's text; figures are file names relative to the report.
std::string ReportMarkdown(const std::vector<SimResult>& results, const std::vector<std::string>& figures);

// Into dir (created if missing): metrics.json, frames.csv and world.json (records.h), then the
// figures drawn by plotter (none when it is null or fails: see Plotter::warning()), then
// report.md, which shows the figures that were drawn.
Status WriteSimOutputs(const std::string& dir, const World& world, const std::vector<SimResult>& results,
                       Plotter* plotter = nullptr);

}  // namespace paplan::sim
