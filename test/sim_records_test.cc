// Tests of tools/sim/records.cc: frames.csv parses, holds a row per frame of every run, and its
// rows agree with the run's metrics (recomputed from the rows); world.json holds the map.
#include "sim/records.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>

#include "sim/worlds.h"
#include "testing/run_command.h"
#include "testing/sim_test_planner.h"

namespace paplan::sim {
namespace {

PlanResult TestPlanner(const PlanRequest& req) { return testing::StraightLinePlanner(req); }

// A minimal RFC 4180 reader: rows of fields (quoted fields may hold commas and quotes).
std::vector<std::vector<std::string>> ParseCsv(const std::string& text) {
  std::vector<std::vector<std::string>> rows(1);
  std::string field;
  bool quoted = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      rows.back().push_back(field);
      field.clear();
    } else if (c == '\n') {
      rows.back().push_back(field);
      field.clear();
      rows.emplace_back();
    } else {
      field += c;
    }
  }
  if (rows.back().empty()) rows.pop_back();
  return rows;
}

// The rows as maps column → text, checked to have the header's width.
std::vector<std::map<std::string, std::string>> Rows(const std::string& text) {
  const auto rows = ParseCsv(text);
  EXPECT_FALSE(rows.empty());
  EXPECT_EQ(rows.front(), FramesCsvColumns());
  std::vector<std::map<std::string, std::string>> out;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].size(), rows.front().size()) << "row " << i;
    std::map<std::string, std::string> m;
    for (std::size_t c = 0; c < rows[i].size() && c < rows.front().size(); ++c) m[rows.front()[c]] = rows[i][c];
    out.push_back(m);
  }
  return out;
}

double Num(const std::string& s) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  EXPECT_TRUE(!s.empty() && *end == '\0') << "not a number: \"" << s << "\"";
  return v;
}

TEST(SimRecords, EveryFrameOfEveryRunIsARowThatAgreesWithTheRunsMetrics) {
  const World w = MakeWorld("box").value();
  SimOptions o = DefaultSimOptions(w);
  o.max_duration_s = 15.0;
  o.runs = 3;
  o.planner = "test, \"quoted\"";  // a label that needs quoting
  const SimResult r = RunSimulation(w, o, TestPlanner).value();
  const auto rows = Rows(FramesCsv({r}));

  std::size_t frames = 0;
  for (const RunResult& run : r.runs) frames += run.frames.size();
  ASSERT_EQ(rows.size(), frames);

  std::size_t next = 0;
  for (const RunResult& run : r.runs) {
    const RunMetrics& m = run.metrics;
    SCOPED_TRACE("run " + std::to_string(m.run) + " (" + ToString(m.end_reason) + ")");
    double features = 0.0, pos_std = 0.0, chord = 0.0, speed_integral = 0.0, squared_error = 0.0;
    int pos_std_frames = 0;
    for (std::size_t k = 0; k < run.frames.size(); ++k, ++next) {
      const auto& row = rows[next];
      EXPECT_EQ(row.at("planner"), o.planner);
      EXPECT_EQ(Num(row.at("run")), m.run);
      EXPECT_EQ(Num(row.at("frame")), static_cast<double>(k));
      EXPECT_NEAR(Num(row.at("t_s")), k / o.depth.rate_hz, 1e-8);
      features += Num(row.at("features_in_fov"));
      squared_error += (Vec3(Num(row.at("x_est_m")), Num(row.at("y_est_m")), Num(row.at("z_est_m"))) -
                        Vec3(Num(row.at("x_true_m")), Num(row.at("y_true_m")), Num(row.at("z_true_m"))))
                           .squaredNorm();
      if (!row.at("pos_std_m").empty()) {
        pos_std += Num(row.at("pos_std_m"));
        ++pos_std_frames;
      }
      // Quaternions are unit and agree with the yaw column (ψ = atan2(−y_B.x, y_B.y), SPEC §3).
      for (const char* which : {"true", "est"}) {
        const std::string s = which;
        const Eigen::Quaterniond q(Num(row.at("qw_" + s)), Num(row.at("qx_" + s)), Num(row.at("qy_" + s)),
                                   Num(row.at("qz_" + s)));
        EXPECT_NEAR(q.norm(), 1.0, 1e-7);
        const Mat3 R = q.toRotationMatrix();
        EXPECT_NEAR(std::atan2(-R(0, 1), R(1, 1)), Num(row.at("yaw_" + s + "_rad")), 1e-6) << s;
      }
      const Vec3 omega(Num(row.at("wx_rad_s")), Num(row.at("wy_rad_s")), Num(row.at("wz_rad_s")));
      EXPECT_NEAR(omega.norm(), Num(row.at("angular_velocity_rad_s")), 1e-6);
      EXPECT_EQ(row.at("plan_status").empty(), k + 1 == run.frames.size() && !m.collision);
      if (k > 0) {
        const auto& prev = rows[next - 1];
        const double t0 = Num(prev.at("t_s")), t1 = Num(row.at("t_s"));
        if (t1 <= m.flight_time_s + 1e-9) {
          chord += std::hypot(std::hypot(Num(row.at("x_true_m")) - Num(prev.at("x_true_m")),
                                         Num(row.at("y_true_m")) - Num(prev.at("y_true_m"))),
                              Num(row.at("z_true_m")) - Num(prev.at("z_true_m")));
          speed_integral += 0.5 * (Num(row.at("speed_m_s")) + Num(prev.at("speed_m_s"))) * (t1 - t0);
        }
      }
    }
    const auto& last = rows[next - 1];
    // Exactly what the metrics average (to the CSV's 9 digits).
    EXPECT_NEAR(features / run.frames.size(), m.mean_features_in_fov, 1e-9);
    EXPECT_NEAR(std::sqrt(squared_error / run.frames.size()), m.rms_pos_error_m, 1e-7);
    EXPECT_LE(m.rms_pos_error_m, m.max_pos_error_m);
    ASSERT_GT(pos_std_frames, 0);
    EXPECT_NEAR(pos_std / pos_std_frames, m.mean_pos_std_m, 1e-8);
    const Vec3 p_true(Num(last.at("x_true_m")), Num(last.at("y_true_m")), Num(last.at("z_true_m")));
    const Vec3 p_est(Num(last.at("x_est_m")), Num(last.at("y_est_m")), Num(last.at("z_est_m")));
    EXPECT_NEAR((p_est - p_true).norm(), m.final_pos_error_m, 1e-7);
    EXPECT_NEAR((p_true - w.goal).norm(), m.final_goal_distance_m, 1e-7);
    if (m.vio_failure) {
      EXPECT_EQ(last.at("vio_status"), "failed");
    }
    // The mean speed from the rows: frame-to-frame chords (shorter than the substep path by the
    // curvature between frames) and the time integral of the speed column, both within 2 %.
    ASSERT_GT(m.flight_time_s, 1.0);
    EXPECT_NEAR(chord / m.flight_time_s, m.mean_speed_m_s, 0.02 * m.mean_speed_m_s);
    EXPECT_NEAR(speed_integral / m.flight_time_s, m.mean_speed_m_s, 0.02 * m.mean_speed_m_s);
    EXPECT_LE(chord, m.path_length_m + 1e-6);
  }
}

TEST(SimRecords, TheWorldMapHoldsTheObstaclesTheLandmarksAndTheMission) {
  const World w = MakeWorld("box").value();
  const nlohmann::json j = WorldMapJson(w);
  EXPECT_EQ(j["name"], "box");
  EXPECT_EQ(j["goal"], nlohmann::json({w.goal.x(), w.goal.y(), w.goal.z()}));
  int obstacles = 0;
  for (const Primitive& p : w.primitives()) obstacles += p.obstacle ? 1 : 0;
  EXPECT_EQ(j["obstacles"].size(), static_cast<std::size_t>(obstacles));
  ASSERT_GT(obstacles, 0);
  EXPECT_EQ(j["obstacles"][0]["kind"], "box");
  EXPECT_GT(j["landmarks"].size(), 100u);
  for (const auto& l : j["landmarks"]) {
    EXPECT_GE(l[0].get<double>(), w.plot_min.x() - 1e-3);
    EXPECT_LE(l[1].get<double>(), w.plot_max.y() + 1e-3);
  }
}

TEST(SimRecords, WritesFramesCsvAndWorldJsonIntoTheFolder) {
  const World w = MakeWorld("plane").value();
  SimOptions o = DefaultSimOptions(w);
  o.max_duration_s = 1.0;
  const SimResult r = RunSimulation(w, o, TestPlanner).value();
  testing::TempDir dir;
  ASSERT_TRUE(WriteRecords(dir.path().string(), w, {r}).ok());
  EXPECT_EQ(Rows(testing::ReadFile(dir.path() / "frames.csv")).size(), r.runs[0].frames.size());
  EXPECT_EQ(nlohmann::json::parse(testing::ReadFile(dir.path() / "world.json"))["name"], "plane");
  EXPECT_FALSE(WriteRecords((dir.path() / "missing" / "folder").string(), w, {r}).ok());
}

}  // namespace
}  // namespace paplan::sim
