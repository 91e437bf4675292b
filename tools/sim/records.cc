#include "sim/records.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <Eigen/Geometry>

#include "sim/atomic_file.h"

namespace paplan::sim {

namespace {

// 9 significant digits; "" for a value that is not finite.
std::string Num(double v) {
  if (!std::isfinite(v)) return "";
  if (v == 0.0) return "0";  // not "-0"
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

// A CSV field: quoted when it holds a comma, a quote or a line break (RFC 4180).
std::string Field(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

Eigen::Quaterniond Quaternion(const Mat3& R) {
  Eigen::Quaterniond q(R);
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // one of ±q, so that a column does not flip sign
  return q;
}

double Round3(double v) { return std::round(v * 1000.0) / 1000.0; }

}  // namespace

const std::vector<std::string>& FramesCsvColumns() {
  static const std::vector<std::string> kColumns = {
      "planner",   "k_perc",    "run",       "frame",          "t_s",         "x_true_m",
      "y_true_m",  "z_true_m",  "x_est_m",   "y_est_m",        "z_est_m",     "qw_true",
      "qx_true",   "qy_true",   "qz_true",   "qw_est",         "qx_est",      "qy_est",
      "qz_est",    "yaw_true_rad", "yaw_est_rad", "features_in_fov", "tracked", "map_size",
      "pos_std_m", "wx_rad_s",  "wy_rad_s",  "wz_rad_s",       "angular_velocity_rad_s", "speed_m_s",
      "path_length_m", "vio_status", "plan_status", "injected", "response"};
  return kColumns;
}

std::string FramesCsv(const std::vector<SimResult>& results) {
  std::ostringstream csv;
  const std::vector<std::string>& cols = FramesCsvColumns();
  for (std::size_t i = 0; i < cols.size(); ++i) csv << (i ? "," : "") << cols[i];
  csv << "\n";
  for (const SimResult& r : results)
    for (const RunResult& run : r.runs)
      for (std::size_t k = 0; k < run.frames.size(); ++k) {
        const FrameRecord& f = run.frames[k];
        const Eigen::Quaterniond qt = Quaternion(f.R_true), qe = Quaternion(f.R_est);
        csv << Field(r.options.planner) << ',' << Num(r.options.k_perc) << ',' << run.metrics.run << ',' << k << ','
            << Num(f.t);
        for (const Vec3* p : {&f.p_true, &f.p_est})
          for (int a = 0; a < 3; ++a) csv << ',' << Num((*p)[a]);
        for (const Eigen::Quaterniond* q : {&qt, &qe})
          csv << ',' << Num(q->w()) << ',' << Num(q->x()) << ',' << Num(q->y()) << ',' << Num(q->z());
        csv << ',' << Num(f.yaw_true) << ',' << Num(f.yaw_est) << ',' << f.features_in_fov << ',' << f.tracked << ','
            << f.map_size << ',' << (f.has_pos_std ? Num(f.pos_std_m) : "");
        for (int a = 0; a < 3; ++a) csv << ',' << Num(f.omega[a]);
        csv << ',' << Num(f.angular_velocity) << ',' << Num(f.speed) << ',' << Num(f.path_length_m) << ','
            << ToString(f.vio) << ',' << Field(f.plan_status) << ',' << Field(f.injected) << ','
            << Field(f.response) << "\n";
      }
  return csv.str();
}

nlohmann::json WorldMapJson(const World& world) {
  using nlohmann::json;
  auto xy = [](const Vec3& p) { return json::array({p.x(), p.y()}); };
  json obstacles = json::array();
  for (const Primitive& p : world.primitives()) {
    if (!p.obstacle) continue;
    switch (p.kind) {
      case PrimitiveKind::kBox:
        obstacles.push_back({{"kind", "box"}, {"min", xy(p.box.center - p.box.half)}, {"max", xy(p.box.center + p.box.half)}});
        break;
      case PrimitiveKind::kCylinder:
        obstacles.push_back({{"kind", "cylinder"}, {"center", xy(p.cylinder.base)}, {"radius", p.cylinder.radius}});
        break;
      case PrimitiveKind::kPlane: {
        // A wall: its horizontal extent.
        const Vec3 h = std::abs(p.plane.u.z()) < std::abs(p.plane.v.z()) ? p.plane.u : p.plane.v;
        obstacles.push_back({{"kind", "wall"}, {"a", xy(p.plane.center - h)}, {"b", xy(p.plane.center + h)}});
        break;
      }
    }
  }
  json landmarks = json::array();
  for (const Landmark& l : world.landmarks()) {
    const Vec2 p = l.position.head<2>();
    if ((p.array() >= world.plot_min.array()).all() && (p.array() <= world.plot_max.array()).all())
      landmarks.push_back({Round3(p.x()), Round3(p.y())});
  }
  return {{"name", world.name()},
          {"start", {world.start.x(), world.start.y(), world.start.z()}},
          {"goal", {world.goal.x(), world.goal.y(), world.goal.z()}},
          {"plot_min", {world.plot_min.x(), world.plot_min.y()}},
          {"plot_max", {world.plot_max.x(), world.plot_max.y()}},
          {"obstacles", obstacles},
          {"landmarks", landmarks}};
}

Status WriteRecords(const std::string& dir, const World& world, const std::vector<SimResult>& results) {
  namespace fs = std::filesystem;
  if (Status s = WriteFileAtomic((fs::path(dir) / "frames.csv").string(), FramesCsv(results)); !s.ok()) return s;
  return WriteFileAtomic((fs::path(dir) / "world.json").string(), WorldMapJson(world).dump() + "\n");
}

}  // namespace paplan::sim
