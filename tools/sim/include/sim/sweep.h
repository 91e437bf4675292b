// The exposure sweep (`paplan sim --exposure-sweep`): the same flights at several exposure
// times (the light level, paper §IV), and what they write beside each exposure's own outputs.
//
// DIR/sweep.json: {"world", "seed", "world_seed", "runs", "planners": [name...],
// "exposures_ms": [...], "sweep": [{"exposure_ms", "dir", "summary": {planner: SimSummary as in
// metrics.json}}]}, in the order the exposures were given. "dir" is the exposure's output
// folder relative to DIR (ExposureDirName).
// DIR/sweep.md: one row per exposure and planner: exposure [ms], planner, mean angular velocity
// [rad/s], mean speed [m/s], features in FOV, pos. std [m], VIO failures, and the goal / stalled
// counts (means over the runs without a VIO failure, as in report.md).
// DIR/sweep.png (figures.h, drawn from sweep.json): mean angular velocity (top) and mean speed
// (bottom) against the exposure, logarithmic x axis, one line per planner.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "paplan/core/status.h"
#include "sim/closed_loop.h"
#include "sim/figures.h"

namespace paplan::sim {

// "0.05,0.5,2,8,20" → {0.05, 0.5, 2, 8, 20} (milliseconds). Every item must be a finite number
// > 0, given once; spaces around an item are allowed. InvalidArgument naming the bad item
// otherwise, and for an empty list or an empty item.
Expected<std::vector<double>> ParseExposureList(const std::string& text);

// The output folder of one exposure: "exp_" + the shortest decimal form, e.g. exp_0.05, exp_20.
std::string ExposureDirName(double exposure_ms);

struct SweepPlanner {
  std::string planner;  // the label of SimOptions::planner, e.g. "aware"
  double k_perc = 0.0;
  SimSummary summary;
};

struct SweepPoint {
  double exposure_ms = 0.0;
  std::string dir;                    // relative to the sweep's folder
  std::vector<SweepPlanner> planners;  // in run order
};

struct Sweep {
  std::string world;
  std::uint64_t seed = 1, world_seed = 1;
  int runs = 0;
  std::vector<SweepPoint> points;  // in the order given
};

// The entry of one exposure from its results (the planners of one `paplan sim` call).
SweepPoint MakeSweepPoint(double exposure_ms, const std::vector<SimResult>& results);

nlohmann::json SweepDocument(const Sweep& sweep);
// with_plot: end with the sweep.png figure.
std::string SweepMarkdown(const Sweep& sweep, bool with_plot = true);

// sweep.json, then sweep.png drawn by plotter (none when it is null or fails), then sweep.md
// (which shows sweep.png when it was drawn), into dir (created if missing).
Status WriteSweepOutputs(const std::string& dir, const Sweep& sweep, Plotter* plotter = nullptr);

}  // namespace paplan::sim
