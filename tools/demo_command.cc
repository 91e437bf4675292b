// `paplan demo`: the full planner on a built-in scene. A vehicle flies at 1 m/s through a
// textured yard with a box and a pillar; the depth image is ray-cast with Embree (tools/sim),
// the features are the scene's landmarks. It plans one frame with the perception-aware and
// the perception-agnostic costs at three light levels, prints the choices and the counters,
// and draws the aware choice at indoor light over the depth image (PNG).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cli_common.h"
#include "commands.h"
#include "paplan/core/flatness.h"
#include "paplan/scheduler/planner_session.h"
#include "sim/depth_camera.h"
#include "sim/world.h"

namespace paplan::tools {

namespace {

using core::Vec3;

sim::World DemoWorld() {
  sim::World w("demo");
  w.AddPlane(sim::HorizontalPlane(Vec3(6.0, 0.0, 0.0), 8.0, 6.0, true), 1.0, "ground", false);
  w.AddPlane(sim::VerticalPlane(Vec3(10.0, 0.0, 2.0), -Vec3::UnitX(), 6.0, 2.0), 4.0, "far wall");
  sim::Box box;
  box.center = Vec3(3.2, 0.9, 1.0);
  box.half = Vec3(0.35, 0.45, 1.0);
  w.AddBox(box, 8.0, "box");
  sim::Cylinder pillar;
  pillar.base = Vec3(5.0, -1.3, 0.0);
  pillar.radius = 0.25;
  pillar.height = 3.0;
  w.AddCylinder(pillar, 8.0, "pillar");
  w.start = Vec3(0.0, 0.0, 1.2);
  w.goal = Vec3(9.0, 0.0, 1.2);
  return w;
}

double MeanBodyRate(const scheduler::Choice& c, const Vec3& goal, double hold_radius) {
  const core::Trajectory tr = c.trajectory();
  const core::YawProfile yaw(tr, goal, c.yaw0.angle, hold_radius);
  double sum = 0.0;
  for (int i = 0; i <= 100; ++i) sum += core::EvaluateFlat(tr, yaw, c.T * i / 100.0).omega.norm();
  return sum / 101.0;
}

cv::Scalar StageColour(core::Stage s) {  // BGR
  switch (s) {
    case core::Stage::kEvaluated: return {80, 220, 80};
    case core::Stage::kCollision: return {60, 60, 230};
    case core::Stage::kPruned:
    case core::Stage::kPerceptionCut: return {160, 160, 160};
    case core::Stage::kPerceptionDegenerate: return {220, 80, 200};
    default: return {40, 160, 250};  // infeasible: input, speed, floor
  }
}

// The depth image (scale 4) with pyramids, candidate end points by reason, features and the
// chosen trajectory.
void DrawOverlay(const std::string& path, const core::DepthImage& depth, const scheduler::FrameCollisionStage& stage,
                 const scheduler::FrameInput& in, const scheduler::FrameResult& r) {
  constexpr int kScale = 4;
  const int W = depth.width(), H = depth.height();
  cv::Mat grey(H, W, CV_8UC1);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const float d = depth.valid(u, v) ? depth.at(u, v) : 12.0f;
      grey.at<unsigned char>(v, u) = static_cast<unsigned char>(std::clamp(255.0 - d * 20.0, 20.0, 255.0));
    }
  cv::Mat img;
  cv::resize(grey, img, cv::Size(W * kScale, H * kScale), 0, 0, cv::INTER_NEAREST);
  cv::cvtColor(img, img, cv::COLOR_GRAY2BGR);
  const core::Mat3 R_CW = stage.R_WC().transpose();
  auto project = [&](const Vec3& p_W, cv::Point* px) {
    const Vec3 c = R_CW * (p_W - stage.t_WC());
    if (c.z() <= 0.05) return false;
    const core::Vec2 uv = in.camera.Project(c);
    *px = cv::Point(static_cast<int>(uv.x() * kScale), static_cast<int>(uv.y() * kScale));
    return uv.x() >= 0 && uv.x() < W && uv.y() >= 0 && uv.y() < H;
  };
  const core::PyramidSet& set = stage.pyramid_set();
  for (int i = 0; i < set.size(); ++i) {
    const core::Pyramid& p = set.pyramid(i);
    cv::rectangle(img, cv::Point(p.x0 * kScale, p.y0 * kScale), cv::Point((p.x1 + 1) * kScale - 1, (p.y1 + 1) * kScale - 1),
                  cv::Scalar(255, 255, 255), 2);
  }
  for (const Vec3& f : in.features) {
    cv::Point px;
    if (project(f, &px)) cv::drawMarker(img, px, cv::Scalar(230, 200, 40), cv::MARKER_CROSS, 5, 1);
  }
  for (const scheduler::CandidateRecord& c : r.candidates) {
    cv::Point px;
    if (project(c.pf, &px)) cv::circle(img, px, 2, StageColour(c.stage), cv::FILLED);
  }
  if (r.best) {
    const core::Trajectory tr = r.best->trajectory();
    std::vector<cv::Point> line;
    for (int i = 0; i <= 60; ++i) {
      cv::Point px;
      if (project(tr.Position(r.best->T * i / 60.0), &px)) line.push_back(px);
    }
    cv::polylines(img, line, false, cv::Scalar(0, 230, 255), 2);
  }
  const std::pair<const char*, cv::Scalar> legend[] = {{"evaluated", StageColour(core::Stage::kEvaluated)},
                                                       {"colliding", StageColour(core::Stage::kCollision)},
                                                       {"infeasible", StageColour(core::Stage::kInfeasibleInput)},
                                                       {"pruned", StageColour(core::Stage::kPruned)},
                                                       {"pyramid", cv::Scalar(255, 255, 255)},
                                                       {"feature", cv::Scalar(230, 200, 40)},
                                                       {"chosen", cv::Scalar(0, 230, 255)}};
  int y = 16;
  for (const auto& [name, colour] : legend) {
    cv::rectangle(img, cv::Point(6, y - 9), cv::Point(16, y + 1), colour, cv::FILLED);
    cv::putText(img, name, cv::Point(22, y), cv::FONT_HERSHEY_SIMPLEX, 0.42, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
    y += 16;
  }
  if (!cv::imwrite(path, img)) throw UsageError("--png: cannot write " + path);
}

nlohmann::json CameraJson(const core::Camera& c) {
  return {{"fx", c.fx},         {"fy", c.fy},           {"cx", c.cx},       {"cy", c.cy},
          {"width", c.width},   {"height", c.height},   {"exposure_s", c.exposure_s},
          {"sigma_px", c.sigma_px}, {"R_BC", JsonMatrix(c.R_BC)}, {"t_BC", JsonVector(c.t_BC)},
          {"z_min", c.z_min},   {"z_max", c.z_max}};
}

// The demo's frame as FRAME.json (SPEC §9) plus its depth image (16UC1 millimetres), so that
// `paplan plan DIR/frame.json` and `paplan verify DIR/frame.json` run on it.
void WriteFrame(const std::string& dir, const cv::Mat& depth_mm, const scheduler::FrameInput& in) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw UsageError("--write-frame: cannot create " + dir + ": " + ec.message());
  const std::filesystem::path d(dir);
  if (!cv::imwrite((d / "depth.png").string(), depth_mm)) throw UsageError("--write-frame: cannot write " + (d / "depth.png").string());
  nlohmann::json features = nlohmann::json::array();
  for (const Vec3& f : in.features) features.push_back(JsonVector(f));
  nlohmann::json planner = {{"profile", core::ToString(in.config.profile)},
                            {"candidates", in.config.candidates},
                            {"seed", in.config.seed},
                            {"k_perc", core::PlannerConfig(in.config.profile).k_perc},  // the aware choice's
                            {"invalid_depth", "max_range"}};
  const nlohmann::json frame = {
      {"depth", {{"path", "depth.png"}, {"scale_m", 1e-3}}},
      {"camera", CameraJson(in.camera)},
      {"vio_camera", CameraJson(*in.vio_camera)},
      {"state",
       {{"p", JsonVector(in.state.p)},
        {"v", JsonVector(in.state.v)},
        {"a", JsonVector(in.state.a)},
        {"R_WB", JsonMatrix(in.state.R_WB)}}},
      {"goal", JsonVector(in.goal)},
      {"features", features},
      {"planner", planner}};
  std::ofstream out(d / "frame.json");
  out << frame.dump(1) << "\n";
  if (!out) throw UsageError("--write-frame: cannot write " + (d / "frame.json").string());
}

}  // namespace

int RunDemo(const DemoOptions& opt) {
  const kernels::Backend backend = ResolveBackend(opt.backend);
  sim::World world = DemoWorld();
  ThrowIfError(world.Build(opt.seed));

  scheduler::FrameInput in;
  in.camera = sim::DefaultDepthCamera();  // 160×120, f = 96.66 (RAPPIDS's planning camera)
  in.vio_camera = core::Camera();         // 640×480, f = 386: the VIO's camera (SPEC §10)
  in.state.p = world.start;
  in.state.v = Vec3(1.0, 0.0, 0.0);
  in.state.R_WB = core::AttitudeFromAcceleration(in.state.a, 0.0);
  in.goal = world.goal;
  in.features = world.LandmarkPositions();
  core::Profile profile = core::Profile::kFlight;
  if (!core::ParseProfile(opt.profile, &profile))
    throw UsageError("--profile: expected flight or paper, got \"" + opt.profile + "\"");
  in.config = core::PlannerConfig(profile);
  in.config.candidates = opt.candidates;
  in.config.seed = opt.seed;
  in.config.depth.invalid = core::InvalidDepthPolicy::kMaxRange;  // the sky is far, not a wall
  in.record_candidates = true;

  sim::DepthCameraOptions depth_options;
  depth_options.camera = in.camera;
  const core::Mat3 R_WC = in.state.R_WB * in.camera.R_BC;
  const sim::DepthFrame rendered =
      sim::RenderDepth(world, depth_options, R_WC, in.state.p + in.state.R_WB * in.camera.t_BC, opt.seed);
  const core::DepthImage depth = rendered.ToDepthImage(in.config.depth);

  std::printf("paplan demo: one planning frame, vehicle at (0, 0, 1.2) m flying 1 m/s towards the goal (9, 0, 1.2) m\n");
  std::printf("past a box and a pillar; depth %dx%d ray-cast, %zu landmark features, %lld candidates, %s backend,\n"
              "the %s profile (docs/configuration.md).\n\n",
              depth.width(), depth.height(), in.features.size(), opt.candidates, kernels::ToString(backend),
              core::ToString(profile));
  std::printf("%-8s %-14s | %6s %6s %5s | %5s %6s | %8s %7s %7s | %5s %5s %5s %5s %4s | %6s\n", "planner", "light",
              "end x", "end y", "T", "m/s", "rad/s", "c_perc", "c_speed", "c_tot", "prune", "infea", "coll", "eval",
              "pyr", "ms");
  for (const auto& [light, exposure] : {std::pair<const char*, double>{"sunny 0.05 ms", 0.05e-3},
                                        {"indoor 8 ms", 8e-3},
                                        {"dark 20 ms", 20e-3}}) {
    // The aware planner is the profile's k_perc; the agnostic one k_perc 0.
    for (const double k_perc : {core::PlannerConfig(profile).k_perc, 0.0}) {
      in.config.k_perc = k_perc;
      in.vio_camera->exposure_s = exposure;
      scheduler::PlannerSession session(in.config, backend);
      const scheduler::FrameResult r = ValueOrThrow(session.Plan(in, depth));
      const scheduler::Counters& c = r.counters;
      if (!r.best) {
        std::printf("%-8s %-14s | no solution\n", k_perc > 0 ? "aware" : "agnostic", light);
        continue;
      }
      const scheduler::Choice& b = *r.best;
      std::printf("%-8s %-14s | %6.2f %6.2f %5.2f | %5.2f %6.2f | %8.5f %+7.3f %+7.3f | %5lld %5lld %5lld %5lld %4lld | %6.1f\n",
                  k_perc > 0 ? "aware" : "agnostic", light, b.pf.x(), b.pf.y(), b.T, (b.pf - b.p0).norm() / b.T,
                  MeanBodyRate(b, in.goal, in.config.yaw_hold_radius), b.c_perc, b.c_speed, b.c_tot, c.pruned(),
                  c.infeasible(), c.colliding(), c.evaluated(), c.pyramids, c.stage_ms.total_ms);
      if (k_perc > 0 && exposure == 8e-3 && !opt.png.empty()) DrawOverlay(opt.png, depth, *session.last_collision(), in, r);
    }
  }
  if (!opt.write_frame.empty()) {
    in.vio_camera->exposure_s = 8e-3;
    WriteFrame(opt.write_frame, rendered.ToMillimetres(), in);
  }
  std::printf("\nColumns: chosen end point and duration, its mean speed and body rate, its costs, and the frame's\n"
              "counters (pruned by the exact speed-cost bound, infeasible, colliding, fully evaluated, pyramids).\n");
  if (!opt.png.empty()) std::printf("Overlay of the aware choice at indoor light: %s\n", opt.png.c_str());
  if (!opt.write_frame.empty())
    std::printf("The frame at indoor light (depth in mm): %s/frame.json; try `paplan plan %s/frame.json`\n",
                opt.write_frame.c_str(), opt.write_frame.c_str());
  return 0;
}

}  // namespace paplan::tools
