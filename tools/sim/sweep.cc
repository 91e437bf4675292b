#include "sim/sweep.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sim/atomic_file.h"
#include "sim/report.h"

namespace paplan::sim {

namespace {

std::string Trim(const std::string& s) {
  const std::size_t b = s.find_first_not_of(" \t"), e = s.find_last_not_of(" \t");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

// The shortest fixed-point decimal that reads back as v, so that distinct exposures get
// distinct names (%.17g, with an exponent, for what needs more than 24 decimals).
std::string Shortest(double v) {
  char buf[64];
  for (int d = 0; d <= 24; ++d) {
    std::snprintf(buf, sizeof buf, "%.*f", d, v);
    if (std::strtod(buf, nullptr) == v) return buf;
  }
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace

Expected<std::vector<double>> ParseExposureList(const std::string& text) {
  if (Trim(text).empty()) return Status::InvalidArgument("expected a comma-separated list of exposures in ms, got \"\"");
  std::vector<double> out;
  std::size_t begin = 0;
  while (true) {
    const std::size_t comma = text.find(',', begin);
    const std::string item = Trim(text.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin));
    if (item.empty()) return Status::InvalidArgument("empty item in \"" + text + "\"");
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(item.c_str(), &end);
    if (end != item.c_str() + item.size() || errno == ERANGE || !std::isfinite(v))
      return Status::InvalidArgument("\"" + item + "\" is not a finite number of milliseconds");
    if (!(v > 0.0)) return Status::InvalidArgument("exposure " + item + " ms: must be > 0");
    for (double w : out)
      if (w == v) return Status::InvalidArgument("exposure " + item + " ms is given twice");
    out.push_back(v);
    if (comma == std::string::npos) break;
    begin = comma + 1;
  }
  return out;
}

std::string ExposureDirName(double exposure_ms) { return "exp_" + Shortest(exposure_ms); }

SweepPoint MakeSweepPoint(double exposure_ms, const std::vector<SimResult>& results) {
  SweepPoint p;
  p.exposure_ms = exposure_ms;
  p.dir = ExposureDirName(exposure_ms);
  for (const SimResult& r : results) p.planners.push_back({r.options.planner, r.options.k_perc, r.summary});
  return p;
}

nlohmann::json SweepDocument(const Sweep& sweep) {
  nlohmann::json planners = nlohmann::json::array(), exposures = nlohmann::json::array(),
                 points = nlohmann::json::array();
  if (!sweep.points.empty())
    for (const SweepPlanner& p : sweep.points.front().planners) planners.push_back(p.planner);
  for (const SweepPoint& pt : sweep.points) {
    exposures.push_back(pt.exposure_ms);
    nlohmann::json summary = nlohmann::json::object();
    for (const SweepPlanner& p : pt.planners) summary[p.planner] = ToJson(p.summary);
    points.push_back({{"exposure_ms", pt.exposure_ms}, {"dir", pt.dir}, {"summary", summary}});
  }
  return {{"world", sweep.world},           {"seed", sweep.seed},       {"world_seed", sweep.world_seed},
          {"runs", sweep.runs},             {"planners", planners},     {"exposures_ms", exposures},
          {"sweep", points}};
}

std::string SweepMarkdown(const Sweep& sweep, bool with_plot) {
  std::ostringstream md;
  md << "# Exposure sweep: " << sweep.world << "\n\n";
  md << sweep.runs << " run(s) per planner and exposure, seed " << sweep.seed << ", world seed " << sweep.world_seed
     << ". Means over the runs without a VIO failure (docs/simulator.md); each exposure's report is in its folder.\n\n";
  md << "| exposure [ms] | planner | angular velocity [rad/s] | speed [m/s] | features in FOV | pos. std [m] | VIO "
        "failures | goal reached | stalled |\n";
  md << "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const SweepPoint& pt : sweep.points)
    for (const SweepPlanner& p : pt.planners) {
      const SimSummary& s = p.summary;
      md << "| [" << Shortest(pt.exposure_ms) << "](" << pt.dir << "/report.md) | " << p.planner << " | "
         << FormatFixed(s.mean_angular_velocity_rad_s, 3) << " | " << FormatFixed(s.mean_speed_m_s, 3) << " | "
         << FormatFixed(s.mean_features_in_fov, 1) << " | " << FormatFixed(s.mean_pos_std_m, 4) << " | " << s.vio_failures << " / "
         << s.runs << " | " << s.goal_reached << " / " << s.runs << " | " << s.stalled << " / " << s.runs << " |\n";
    }
  if (with_plot) md << "\n![angular velocity and speed against exposure](sweep.png)\n";
  return md.str();
}

Status WriteSweepOutputs(const std::string& dir, const Sweep& sweep, Plotter* plotter) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return Status::InvalidArgument("out: cannot create directory " + dir + ": " + ec.message());
  if (Status s = WriteFileAtomic((fs::path(dir) / "sweep.json").string(), SweepDocument(sweep).dump(2) + "\n");
      !s.ok())
    return s;
  std::vector<std::string> figures;
  const bool plotted = plotter != nullptr && plotter->Draw("sweep", dir, &figures) && !figures.empty();
  return WriteFileAtomic((fs::path(dir) / "sweep.md").string(), SweepMarkdown(sweep, plotted));
}

}  // namespace paplan::sim
