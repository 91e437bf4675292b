#include "sim/closed_loop.h"

#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>

#include "paplan/kernels/perception_reference.h"
#include "sim/random.h"
#include "sim/worlds.h"

namespace paplan::sim {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Random streams of one run.
enum Stream : std::uint64_t { kSensorStream = 1, kImuStream = 2, kDepthStream = 3, kPlannerStream = 4 };

}  // namespace

Status SimOptions::Validate() const {
  if (runs < 1) return Status::InvalidArgument("runs: must be >= 1, got " + std::to_string(runs));
  if (!(max_duration_s > 0.0)) return Status::InvalidArgument("max_duration_s: must be > 0");
  if (substeps < 1) return Status::InvalidArgument("substeps: must be >= 1");
  if (!(goal_tolerance_m > 0.0)) return Status::InvalidArgument("goal_tolerance_m: must be > 0");
  if (!(stall_s >= 0.0)) return Status::InvalidArgument("stall_s: must be >= 0");
  if (!(stall_speed_m_s >= 0.0)) return Status::InvalidArgument("stall_speed_m_s: must be >= 0");
  if (!(radius_true_m >= 0.0)) return Status::InvalidArgument("radius_true_m: must be >= 0");
  if (!(k_perc >= 0.0 && std::isfinite(k_perc))) return Status::InvalidArgument("k_perc: must be finite and >= 0");
  if (!(features.camera.exposure_s >= 0.0))
    return Status::InvalidArgument("exposure: must be >= 0 s, got " + std::to_string(features.camera.exposure_s));
  for (const Status& s : {depth.Validate(), features.Validate(), vio.Validate(), vehicle.Validate()})
    if (!s.ok()) return s;
  return Status::Ok();
}

SimOptions DefaultSimOptions(const World& world) {
  SimOptions o;
  o.world = world.name();
  o.features.camera.exposure_s = world.default_exposure_s;
  return o;
}

const char* ToString(EndReason r) {
  switch (r) {
    case EndReason::kGoal: return "goal";
    case EndReason::kCollision: return "collision";
    case EndReason::kVioFailure: return "vio_failure";
    case EndReason::kStalled: return "stalled";
    case EndReason::kTimeout: return "timeout";
  }
  return "?";
}

Expected<RunResult> RunOnce(const World& world, const SimOptions& o, const PlannerFn& planner, int run) {
  if (!world.built()) return Status::InvalidArgument("world " + world.name() + ": not built");
  if (!planner) return Status::InvalidArgument("planner: no planner function given");
  RunResult result;
  RunMetrics& m = result.metrics;
  m.run = run;
  m.seed = DeriveSeed(o.seed, static_cast<std::uint64_t>(run));
  Rng sensor_rng(DeriveSeed(m.seed, kSensorStream));
  Rng imu_rng(DeriveSeed(m.seed, kImuStream));

  Vehicle vehicle(o.vehicle, world.start, world.start_yaw);
  Vio vio(o.vio, o.features.camera);
  vio.Initialize(vehicle.state().R_WB, vehicle.state().position);
  const double dt = 1.0 / o.depth.rate_hz;
  const double step = dt / o.substeps;
  core::FlatState previous = vehicle.state();
  double angular_integral = 0.0, pos_std_sum = 0.0, features_sum = 0.0;
  int pos_std_frames = 0;
  m.min_clearance_m = world.Distance(vehicle.state().position);
  bool ended = false;
  // The rest that may become a stall: when it began and the flight metrics at that moment.
  double rest_since = 0.0, rest_path = 0.0, rest_angular = 0.0;
  bool resting = true;

  for (int k = 0; !ended; ++k) {
    const double t = k * dt;
    const core::FlatState& state = vehicle.state();
    // 1. Sensing and estimation.
    const FeatureFrame features = ObserveFeatures(world, o.features, PoseSampleOf(state, t), sensor_rng);
    const ImuMeasurement imu = k == 0 ? ImuMeasurement() : SimulateImu(previous, state, o.vio.imu, imu_rng);
    previous = state;
    const VioEstimate est = vio.Process(features, imu);

    FrameRecord rec;
    rec.t = t;
    rec.p_true = state.position;
    rec.p_est = est.p_WB;
    rec.yaw_true = state.yaw;
    rec.yaw_est = est.yaw;
    rec.features_in_fov = static_cast<int>(features.observations.size());
    rec.tracked = est.tracked;
    rec.map_size = est.map_size;
    rec.has_pos_std = est.has_pos_std;
    rec.pos_std_m = est.has_pos_std ? est.PosStdMean() : kNaN;
    rec.angular_velocity = state.omega.norm();
    rec.speed = state.velocity.norm();
    rec.vio = est.status;
    ++m.frames;
    features_sum += rec.features_in_fov;
    if (est.has_pos_std) {
      pos_std_sum += rec.pos_std_m;
      ++pos_std_frames;
    }
    if (est.status == VioStatus::kLost) ++m.lost_frames;
    const double error = (est.p_WB - state.position).norm();
    m.final_pos_error_m = error;
    m.max_pos_error_m = std::max(m.max_pos_error_m, error);
    m.flight_time_s = t;
    m.final_goal_distance_m = (state.position - world.goal).norm();
    if (state.velocity.norm() >= o.stall_speed_m_s) {
      resting = false;
    } else if (!resting) {
      resting = true;
      rest_since = t;
      rest_path = m.path_length_m;
      rest_angular = angular_integral;
    }

    // 2. The end of the run.
    if (est.status == VioStatus::kFailed) {
      m.vio_failure = true;
      m.end_reason = EndReason::kVioFailure;
      ended = true;
    } else if ((est.p_WB - world.goal).norm() <= o.goal_tolerance_m) {
      m.goal_reached = true;
      m.end_reason = EndReason::kGoal;
      ended = true;
    } else if (o.stall_s > 0.0 && resting && t - rest_since >= o.stall_s - 1e-9) {
      m.end_reason = EndReason::kStalled;
      m.flight_time_s = rest_since;
      m.path_length_m = rest_path;
      angular_integral = rest_angular;
      ended = true;
    } else if (t >= o.max_duration_s) {
      m.end_reason = EndReason::kTimeout;
      ended = true;
    }
    if (ended) {
      result.frames.push_back(rec);
      break;
    }

    // 3. Depth and planning, from the estimate only.
    PlanRequest req;
    req.frame = k;
    req.time_s = t;
    const Mat3 R_WC = state.R_WB * o.depth.camera.R_BC;
    const Vec3 t_WC = state.position + state.R_WB * o.depth.camera.t_BC;
    req.depth = RenderDepth(world, o.depth, R_WC, t_WC, DeriveSeed(DeriveSeed(m.seed, kDepthStream), k))
                    .ToDepthImage(o.depth_policy);
    req.depth_camera = o.depth.camera;
    req.vio_camera = o.features.camera;
    req.estimated_state.p = est.p_WB;
    req.estimated_state.v = est.v_W;
    req.estimated_state.a = est.a_W;
    req.estimated_state.R_WB = est.R_WB;
    req.estimated_yaw = est.yaw;
    req.goal = world.goal;
    req.vio_landmarks = vio.Landmarks();
    req.k_perc = o.k_perc;
    req.yaw_hold_radius = o.yaw_hold_radius_m;
    req.seed = DeriveSeed(DeriveSeed(m.seed, kPlannerStream), k);
    req.has_incumbent = vehicle.Incumbent(est.p_WB, est.v_W, est.a_W, est.yaw, &req.incumbent);
    PlanResult plan;
    try {
      plan = planner(req);
    } catch (const std::exception& e) {
      return Status::Internal(std::string("planner: threw at frame ") + std::to_string(k) + ": " + e.what());
    } catch (...) {
      return Status::Internal("planner: threw at frame " + std::to_string(k));
    }
    rec.plan_status = plan.status.empty() ? (plan.ok ? "ok" : "no_solution") : plan.status;
    if (plan.ok) {
      if (!(plan.trajectory.duration() > 0.0) || (plan.trajectory.Position(0.0) - est.p_WB).norm() > 1e-6)
        return Status::Internal("planner: the trajectory of frame " + std::to_string(k) +
                                " must start at estimated_state.p and last > 0 s");
      vehicle.Follow(plan.trajectory, world.goal, o.yaw_hold_radius_m, est.yaw);
      ++m.plans_ok;
    } else {
      ++m.plans_failed;
    }
    result.frames.push_back(rec);

    // 5. Flying to the next frame, checking the true geometry.
    for (int s = 1; s <= o.substeps && !ended; ++s) {
      const Vec3 before = vehicle.state().position;
      vehicle.AdvanceTo(t + s * step);
      const core::FlatState& now = vehicle.state();
      m.path_length_m += (now.position - before).norm();
      angular_integral += now.omega.norm() * step;
      const double clearance = world.Distance(now.position);
      m.min_clearance_m = std::min(m.min_clearance_m, clearance);
      if (clearance <= o.radius_true_m) {
        m.collision = true;
        m.end_reason = EndReason::kCollision;
        m.flight_time_s = t + s * step;
        ended = true;
      }
    }
  }
  m.mean_features_in_fov = features_sum / m.frames;
  m.mean_pos_std_m = pos_std_frames > 0 ? pos_std_sum / pos_std_frames : kNaN;
  m.mean_angular_velocity_rad_s = m.flight_time_s > 0.0 ? angular_integral / m.flight_time_s : 0.0;
  m.mean_speed_m_s = m.flight_time_s > 0.0 ? m.path_length_m / m.flight_time_s : 0.0;
  return result;
}

SimSummary Summarize(const std::vector<RunResult>& runs) {
  SimSummary s;
  s.runs = static_cast<int>(runs.size());
  double e = 0.0, sd = 0.0, w = 0.0, f = 0.0, v = 0.0, g = 0.0;
  int sd_runs = 0;
  for (const RunResult& r : runs) {
    const RunMetrics& m = r.metrics;
    s.vio_failures += m.vio_failure ? 1 : 0;
    s.collisions += m.collision ? 1 : 0;
    s.goal_reached += m.goal_reached ? 1 : 0;
    s.stalled += m.end_reason == EndReason::kStalled ? 1 : 0;
    if (m.vio_failure) continue;
    ++s.runs_in_means;
    e += m.final_pos_error_m;
    w += m.mean_angular_velocity_rad_s;
    f += m.mean_features_in_fov;
    v += m.mean_speed_m_s;
    g += m.final_goal_distance_m;
    if (std::isfinite(m.mean_pos_std_m)) {
      sd += m.mean_pos_std_m;
      ++sd_runs;
    }
  }
  const double n = s.runs_in_means;
  s.mean_final_pos_error_m = n > 0 ? e / n : kNaN;
  s.mean_angular_velocity_rad_s = n > 0 ? w / n : kNaN;
  s.mean_features_in_fov = n > 0 ? f / n : kNaN;
  s.mean_speed_m_s = n > 0 ? v / n : kNaN;
  s.mean_final_goal_distance_m = n > 0 ? g / n : kNaN;
  s.mean_pos_std_m = sd_runs > 0 ? sd / sd_runs : kNaN;
  return s;
}

Expected<SimResult> RunSimulation(const World& world, const SimOptions& options, const PlannerFn& planner,
                                  const ProgressFn& progress) {
  Status s = options.Validate();
  if (!s.ok()) return s;
  SimResult out;
  out.options = options;
  for (int i = 0; i < options.runs; ++i) {
    Expected<RunResult> r = RunOnce(world, options, planner, i);
    if (!r.ok()) return r.status();
    if (progress) {
      const RunMetrics& m = r->metrics;
      char line[256];
      std::snprintf(line, sizeof line,
                    "sim %s/%s: run %d/%d %s after %.1f s, %.1f m, %.2f m from the goal; final error %.3f m, %.0f "
                    "features, %.2f m/s, %.2f rad/s",
                    options.world.c_str(), options.planner.c_str(), i + 1, options.runs, ToString(m.end_reason),
                    m.flight_time_s, m.path_length_m, m.final_goal_distance_m, m.final_pos_error_m,
                    m.mean_features_in_fov, m.mean_speed_m_s, m.mean_angular_velocity_rad_s);
      progress(line);
    }
    out.runs.push_back(std::move(r).value());
  }
  out.summary = Summarize(out.runs);
  return out;
}

Expected<SimResult> RunSimulation(const SimOptions& options, const PlannerFn& planner, const ProgressFn& progress) {
  Expected<World> world = MakeWorld(options.world, options.world_seed);
  if (!world.ok()) return world.status();
  return RunSimulation(*world, options, planner, progress);
}

}  // namespace paplan::sim
