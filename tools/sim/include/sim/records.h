// What a researcher takes away from a `paplan sim` folder besides metrics.json and report.md
// (docs/simulator.md, "Per-frame records"): frames.csv, one row per frame of every run, and
// world.json, the map the figures are drawn on. tools/sim/plot_run.py reads both.
//
// frames.csv: RFC 4180 comma-separated, one header row (FramesCsvColumns), then one row per
// FrameRecord in run order (planner by planner, run by run, frame by frame). Units: SI, world
// frame W (SPEC §1), angles in rad; attitudes R_WB as unit quaternions (w, x, y, z) with w >= 0;
// ω the true body rates (body frame). An empty field is a value that does not exist (pos_std
// on a frame without a successful PnP; plan_status on the last frame, where the planner was not
// called). Numbers are written with 9 significant digits. The last two columns: `injected`, the
// faults that acted at the frame (FrameRecord::injected, "depth_drop+gust"; empty when none),
// and `response`, what the planner said it noticed and did (PlanResult::response).
//
// world.json: {"name", "start": [x, y, z], "goal": [x, y, z], "plot_min": [x, y],
// "plot_max": [x, y], "obstacles": [{"kind": "box", "min": [x, y], "max": [x, y]} |
// {"kind": "cylinder", "center": [x, y], "radius": r} | {"kind": "wall", "a": [x, y],
// "b": [x, y]}], "landmarks": [[x, y], ...]} (x-y only: a map seen from above; landmarks
// inside plot_min … plot_max, rounded to the millimetre).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/closed_loop.h"

namespace paplan::sim {

// The header row's column names, in order.
const std::vector<std::string>& FramesCsvColumns();

// The whole CSV text (header and rows) of the results.
std::string FramesCsv(const std::vector<SimResult>& results);

nlohmann::json WorldMapJson(const World& world);

// frames.csv and world.json into dir (which must exist).
Status WriteRecords(const std::string& dir, const World& world, const std::vector<SimResult>& results);

}  // namespace paplan::sim
