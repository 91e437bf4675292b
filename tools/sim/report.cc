#include "sim/report.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "sim/atomic_file.h"
#include "sim/records.h"

namespace paplan::sim {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

nlohmann::json Num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }


std::string Percent(double v) {
  if (!std::isfinite(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%+.1f %%", v);
  return buf;
}

// The paper's "original" (k_perc = 0) and "proposed" (k_perc > 0) among the results.
bool FindPair(const std::vector<SimResult>& results, const SimResult** original, const SimResult** proposed) {
  *original = *proposed = nullptr;
  for (const SimResult& r : results) {
    if (r.options.k_perc == 0.0 && *original == nullptr) *original = &r;
    if (r.options.k_perc > 0.0 && *proposed == nullptr) *proposed = &r;
  }
  return *original != nullptr && *proposed != nullptr;
}

// "new / kept / braking / no solution / other" frame counts for a table cell.
std::string PlanCountsCell(const PlanCounts& c) {
  return std::to_string(c.new_plan) + " / " + std::to_string(c.incumbent_kept) + " / " + std::to_string(c.braking) +
         " / " + std::to_string(c.no_solution) + " / " + std::to_string(c.other);
}

}  // namespace

std::string FormatFixed(double v, int digits) {
  if (!std::isfinite(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

nlohmann::json ToJson(const PlanCounts& c) {
  return {{ToString(PlanOutcome::kNewPlan), c.new_plan},
          {ToString(PlanOutcome::kIncumbentKept), c.incumbent_kept},
          {ToString(PlanOutcome::kBraking), c.braking},
          {ToString(PlanOutcome::kNoSolution), c.no_solution},
          {ToString(PlanOutcome::kOther), c.other}};
}

nlohmann::json ToJson(const FaultCounts& c) {
  nlohmann::json j = nlohmann::json::object();
  for (int i = 0; i < kFaultClasses; ++i)
    if (static_cast<FaultClass>(i) != FaultClass::kWind) j[ToString(static_cast<FaultClass>(i))] = c.frames[i];
  return j;
}

nlohmann::json ToJson(const RunMetrics& m) {
  return {{"run", m.run},
          {"seed", m.seed},
          {"final_pos_error_m", Num(m.final_pos_error_m)},
          {"rms_pos_error_m", Num(m.rms_pos_error_m)},
          {"mean_pos_std_m", Num(m.mean_pos_std_m)},
          {"mean_angular_velocity_rad_s", Num(m.mean_angular_velocity_rad_s)},
          {"mean_features_in_fov", Num(m.mean_features_in_fov)},
          {"mean_speed_m_s", Num(m.mean_speed_m_s)},
          {"vio_failure", m.vio_failure},
          {"collision", m.collision},
          {"goal_reached", m.goal_reached},
          {"end", ToString(m.end_reason)},
          {"flight_time_s", Num(m.flight_time_s)},
          {"path_length_m", Num(m.path_length_m)},
          {"final_goal_distance_m", Num(m.final_goal_distance_m)},
          {"min_clearance_m", Num(m.min_clearance_m)},
          {"max_pos_error_m", Num(m.max_pos_error_m)},
          {"frames", m.frames},
          {"lost_frames", m.lost_frames},
          {"plan_frames", ToJson(m.plans)},
          {"unplanned_frames", m.unplanned_frames},
          {"injected", ToJson(m.injected)}};
}

nlohmann::json ToJson(const SimSummary& s) {
  return {{"mean_final_pos_error_m", Num(s.mean_final_pos_error_m)},
          {"mean_rms_pos_error_m", Num(s.mean_rms_pos_error_m)},
          {"mean_pos_std_m", Num(s.mean_pos_std_m)},
          {"mean_angular_velocity_rad_s", Num(s.mean_angular_velocity_rad_s)},
          {"mean_features_in_fov", Num(s.mean_features_in_fov)},
          {"mean_speed_m_s", Num(s.mean_speed_m_s)},
          {"vio_failures", s.vio_failures},
          {"collisions", s.collisions},
          {"goal_reached", s.goal_reached},
          {"stalled", s.stalled},
          {"mean_final_goal_distance_m", Num(s.mean_final_goal_distance_m)},
          {"plan_frames", ToJson(s.plans)},
          {"unplanned_frames", s.unplanned_frames},
          {"injected", ToJson(s.injected)},
          {"runs", s.runs},
          {"runs_in_means", s.runs_in_means}};
}

nlohmann::json ToJson(const SimResult& r) {
  nlohmann::json runs = nlohmann::json::array();
  for (const RunResult& run : r.runs) runs.push_back(ToJson(run.metrics));
  return {{"world", r.options.world},
          {"planner", r.options.planner},
          {"k_perc", r.options.k_perc},
          {"exposure_ms", r.options.features.camera.exposure_s * 1e3},
          {"seed", r.options.seed},
          {"depth_sensor", r.options.depth.model},
          {"latency_frames", r.options.latency_frames},
          {"vehicle", r.options.vehicle.rigid_body ? "rigid" : "perfect"},
          {"vio_map", r.options.vio_known_map ? "true" : "estimated"},
          {"faults", ToString(r.options.faults)},
          {"runs", runs},
          {"summary", ToJson(r.summary)}};
}

nlohmann::json MetricsDocument(const std::vector<SimResult>& results) {
  if (results.size() == 1) return ToJson(results.front());
  nlohmann::json doc = {{"runs", nlohmann::json::array()}, {"summary", nlohmann::json::object()},
                        {"planners", nlohmann::json::array()}};
  for (const SimResult& r : results) {
    nlohmann::json one = ToJson(r);
    for (nlohmann::json run : one["runs"]) {
      run["planner"] = r.options.planner;
      doc["runs"].push_back(run);
    }
    doc["summary"][r.options.planner] = one["summary"];
    doc["planners"].push_back(one);
  }
  return doc;
}

double PercentDifference(double original, double proposed) {
  if (!std::isfinite(original) || !std::isfinite(proposed) || original == 0.0) return kNaN;
  return 100.0 * (proposed - original) / original;
}

bool PaperResults(const std::string& world, PaperTable* t) {
  // Tables I–III of the paper (original = perception-agnostic RAPPIDS, proposed = k_perc 100).
  if (world == "indoor") {
    *t = {{0.141, 0.114}, {kNaN, kNaN}, {1.390, 1.052}, {97.892, 103.806}, {1.376, 1.298}, {2, 0}, 12};
    return true;
  }
  if (world == "road") {
    *t = {{kNaN, kNaN}, {0.0259, 0.0213}, {0.821, 0.789}, {45.379, 50.997}, {2.419, 2.225}, {0, 0}, 3};
    return true;
  }
  if (world == "forest") {
    *t = {{kNaN, kNaN}, {0.0172, 0.0128}, {0.810, 0.710}, {45.469, 54.846}, {2.392, 2.259}, {0, 0}, 3};
    return true;
  }
  return false;
}

std::string ReportMarkdown(const std::vector<SimResult>& results, const std::vector<std::string>& figures) {
  std::ostringstream md;
  if (results.empty()) return "# Simulation report\n\nNo results.\n";
  const SimOptions& o = results.front().options;
  md << "# Simulation report: " << o.world << "\n\n";
  md << "Closed-loop runs of `" << o.world << "` with " << o.runs << " run(s) per planner, exposure " << FormatFixed(o.features.camera.exposure_s * 1e3, 3) << " ms, σ_n " << FormatFixed(o.features.camera.sigma_px, 1)
     << " px. VIO camera " << o.features.camera.width << "×" << o.features.camera.height << " (f = "
     << FormatFixed(o.features.camera.fx, 1) << " px); depth camera " << o.depth.camera.width << "×" << o.depth.camera.height
 << " at " << FormatFixed(o.depth.rate_hz, 0) << " Hz, sensor model `" << o.depth.model << "`; planning latency "
     << o.latency_frames << " frame(s); vehicle " << (o.vehicle.rigid_body ? "rigid body" : "perfect tracking")
     << "; VIO map " << (o.vio_known_map ? "the true landmarks (oracle)" : "triangulated")
     << (o.faults.any() ? "; injected faults `" + ToString(o.faults) + "`" : std::string("; no injected faults"))
     << "; true radius " << FormatFixed(o.radius_true_m, 2)
     << " m. The metrics are defined in docs/simulator.md; the means leave out the runs whose VIO failed, as the "
        "paper's do.\n\n";

  md << "## Summary\n\n";
  md << "| planner | k_perc | seed | goal reached | stalled | collisions | VIO failures | final distance to goal [m] | "
        "final pos. error [m] | pos. std [m] | angular velocity [rad/s] | features in FOV | speed [m/s] | "
        "plan frames: new / kept / braking / no solution / other |\n";
  md << "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const SimResult& r : results) {
    const SimSummary& s = r.summary;
    md << "| " << r.options.planner << " | " << r.options.k_perc << " | " << r.options.seed << " | " << s.goal_reached << " / " << s.runs << " | "
       << s.stalled << " / " << s.runs << " | " << s.collisions << " / " << s.runs << " | " << s.vio_failures << " / "
       << s.runs << " | " << FormatFixed(s.mean_final_goal_distance_m, 2) << " | " << FormatFixed(s.mean_final_pos_error_m, 3) << " | " << FormatFixed(s.mean_pos_std_m, 4) << " | "
       << FormatFixed(s.mean_angular_velocity_rad_s, 3) << " | " << FormatFixed(s.mean_features_in_fov, 1) << " | "
       << FormatFixed(s.mean_speed_m_s, 3) << " | " << PlanCountsCell(s.plans) << " |\n";
  }

  const SimResult *orig = nullptr, *prop = nullptr;
  if (FindPair(results, &orig, &prop)) {
    PaperTable paper;
    const bool has_paper = PaperResults(o.world, &paper);
    const SimSummary &a = orig->summary, &b = prop->summary;
    md << "\n## Comparison (paper style)\n\n";
    md << "original = `" << orig->options.planner << "` (k_perc 0, perception-agnostic), proposed = `"
       << prop->options.planner << "` (k_perc " << prop->options.k_perc << ").\n\n";
    md << "| | original | proposed | difference |" << (has_paper ? " paper: original | paper: proposed | paper: difference |" : "")
       << "\n| --- | --- | --- | --- |" << (has_paper ? " --- | --- | --- |" : "") << "\n";
    auto row = [&](const char* name, double x, double y, int digits, const double* p) {
      md << "| " << name << " | " << FormatFixed(x, digits) << " | " << FormatFixed(y, digits) << " | " << Percent(PercentDifference(x, y))
         << " |";
      if (has_paper) md << " " << FormatFixed(p[0], digits) << " | " << FormatFixed(p[1], digits) << " | " << Percent(PercentDifference(p[0], p[1])) << " |";
      md << "\n";
    };
    row("mean final pos. est. error [m]", a.mean_final_pos_error_m, b.mean_final_pos_error_m, 3, paper.final_pos_error_m);
    row("mean pos. est. std [m]", a.mean_pos_std_m, b.mean_pos_std_m, 4, paper.pos_std_m);
    row("mean angular velocity [rad/s]", a.mean_angular_velocity_rad_s, b.mean_angular_velocity_rad_s, 3,
        paper.angular_velocity_rad_s);
    row("mean feature number in FOV", a.mean_features_in_fov, b.mean_features_in_fov, 1, paper.features_in_fov);
    row("mean speed [m/s]", a.mean_speed_m_s, b.mean_speed_m_s, 3, paper.speed_m_s);
    md << "| VIO failures | " << a.vio_failures << " / " << a.runs << " | " << b.vio_failures << " / " << b.runs << " | |";
    if (has_paper)
      md << " " << paper.vio_failures[0] << " / " << paper.runs << " | " << paper.vio_failures[1] << " / " << paper.runs
         << " | |";
    md << "\n| collisions | " << a.collisions << " / " << a.runs << " | " << b.collisions << " / " << b.runs << " | |"
       << (has_paper ? " | | |" : "") << "\n";
    md << "| goal reached | " << a.goal_reached << " / " << a.runs << " | " << b.goal_reached << " / " << b.runs << " | |"
       << (has_paper ? " | | |" : "") << "\n";
    md << "| stalled | " << a.stalled << " / " << a.runs << " | " << b.stalled << " / " << b.runs << " | |"
       << (has_paper ? " | | |" : "") << "\n";
  }

  if (o.faults.any()) {
    // The frames at which each class acted, per planner over its runs (frames.csv's `injected`).
    md << "\n## Injected faults\n\n`" << ToString(o.faults) << "` (docs/simulator.md, \"Faults\"): the frames at which "
       << "each fault acted, over the runs; unplanned: the frames whose planner call a fault skipped.\n\n| planner |";
    for (int i = 0; i < kFaultClasses; ++i)
      if (static_cast<FaultClass>(i) != FaultClass::kWind) md << " " << ToString(static_cast<FaultClass>(i)) << " |";
    md << " unplanned |\n| --- |";
    for (int i = 0; i < kFaultClasses; ++i) md << (static_cast<FaultClass>(i) != FaultClass::kWind ? " --- |" : "");
    md << " --- |\n";
    for (const SimResult& r : results) {
      md << "| " << r.options.planner << " |";
      for (int i = 0; i < kFaultClasses; ++i)
        if (static_cast<FaultClass>(i) != FaultClass::kWind) md << " " << r.summary.injected.frames[i] << " |";
      md << " " << r.summary.unplanned_frames << " |\n";
    }
  }

  if (!figures.empty()) {
    md << "\n## Figures\n\n";
    for (const std::string& f : figures) md << "![" << f << "](" << f << ")\n\n";
  }

  md << "## Runs\n\n";
  md << "| planner | run | end | flight time [s] | path [m] | to goal [m] | final error [m] | max error [m] | pos. std [m] | "
        "angular velocity [rad/s] | features | speed [m/s] | min clearance [m] | lost frames | "
        "plan frames: new / kept / braking / no solution / other |\n";
  md << "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const SimResult& r : results)
    for (const RunResult& run : r.runs) {
      const RunMetrics& m = run.metrics;
      md << "| " << r.options.planner << " | " << m.run << " | " << ToString(m.end_reason) << " | "
         << FormatFixed(m.flight_time_s, 2) << " | " << FormatFixed(m.path_length_m, 2) << " | " << FormatFixed(m.final_goal_distance_m, 2) << " | "
         << FormatFixed(m.final_pos_error_m, 3) << " | "
         << FormatFixed(m.max_pos_error_m, 3) << " | " << FormatFixed(m.mean_pos_std_m, 4) << " | "
         << FormatFixed(m.mean_angular_velocity_rad_s, 3) << " | " << FormatFixed(m.mean_features_in_fov, 1) << " | "
         << FormatFixed(m.mean_speed_m_s, 3) << " | " << FormatFixed(m.min_clearance_m, 2) << " | " << m.lost_frames << " | "
         << PlanCountsCell(m.plans) << " |\n";
    }
  return md.str();
}

Status WriteSimOutputs(const std::string& dir, const World& world, const std::vector<SimResult>& results,
                       Plotter* plotter) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return Status::InvalidArgument("out: cannot create directory " + dir + ": " + ec.message());
  if (Status s = WriteRecords(dir, world, results); !s.ok()) return s;
  if (Status s = WriteFileAtomic((fs::path(dir) / "metrics.json").string(), MetricsDocument(results).dump(2) + "\n");
      !s.ok())
    return s;
  std::vector<std::string> figures;
  if (plotter != nullptr) plotter->Draw("run", dir, &figures);
  return WriteFileAtomic((fs::path(dir) / "report.md").string(), ReportMarkdown(results, figures));
}

}  // namespace paplan::sim
