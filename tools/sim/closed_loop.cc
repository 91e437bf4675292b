#include "sim/closed_loop.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <exception>
#include <limits>
#include <optional>
#include <utility>

#include "paplan/kernels/perception_reference.h"
#include "sim/random.h"
#include "sim/worlds.h"

namespace paplan::sim {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Random streams of one run.
enum Stream : std::uint64_t { kSensorStream = 1, kImuStream = 2, kDepthStream = 3, kPlannerStream = 4, kFaultStream = 5 };

}  // namespace

Status SimOptions::Validate() const {
  if (runs < 1) return Status::InvalidArgument("runs: must be >= 1, got " + std::to_string(runs));
  if (!(max_duration_s > 0.0)) return Status::InvalidArgument("max_duration_s: must be > 0");
  if (substeps < 1) return Status::InvalidArgument("substeps: must be >= 1");
  if (!(goal_tolerance_m > 0.0)) return Status::InvalidArgument("goal_tolerance_m: must be > 0");
  if (!(stall_s >= 0.0)) return Status::InvalidArgument("stall_s: must be >= 0");
  if (!(stall_speed_m_s >= 0.0)) return Status::InvalidArgument("stall_speed_m_s: must be >= 0");
  if (!(stall_turn_rad_s >= 0.0)) return Status::InvalidArgument("stall_turn_rad_s: must be >= 0");
  if (!(radius_true_m >= 0.0)) return Status::InvalidArgument("radius_true_m: must be >= 0");
  if (!(k_perc >= 0.0 && std::isfinite(k_perc))) return Status::InvalidArgument("k_perc: must be finite and >= 0");
  if (latency_frames < 0 || latency_frames > 15)
    return Status::InvalidArgument("latency_frames: must be in [0, 15], got " + std::to_string(latency_frames));
  if (!(features.camera.exposure_s >= 0.0))
    return Status::InvalidArgument("exposure: must be >= 0 s, got " + std::to_string(features.camera.exposure_s));
  for (const Status& s : {depth.Validate(), features.Validate(), vio.Validate(), vehicle.Validate()})
    if (!s.ok()) return s;
  if (Status s = faults.Validate(); !s.ok()) return Status::InvalidArgument("faults: " + s.message());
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

namespace {

// One closed-loop flight: the vehicle, the VIO, the run's random streams and the metrics as
// they accumulate. RunOnce takes it through the steps of closed_loop.h frame by frame; each
// step is one method.
class Flight {
 public:
  Flight(const World& world, const SimOptions& o, const PlannerFn& planner, int run)
      : world_(world),
        o_(o),
        planner_(planner),
        vehicle_(o.vehicle, world.start, world.start_yaw),
        vio_(o.vio, o.features.camera),
        dt_(1.0 / o.depth.rate_hz),
        step_(dt_ / o.substeps) {
    RunMetrics& m = result_.metrics;
    m.run = run;
    m.seed = DeriveSeed(o.seed, static_cast<std::uint64_t>(run));
    sensor_rng_.seed(DeriveSeed(m.seed, kSensorStream));
    imu_rng_.seed(DeriveSeed(m.seed, kImuStream));
    vio_.Initialize(vehicle_.state().R_WB, vehicle_.state().position);
    if (o.vio_known_map) {
      std::vector<Vec3> points;
      points.reserve(world.landmarks().size());
      for (const Landmark& l : world.landmarks()) points.push_back(l.position);
      vio_.SetKnownMap(std::move(points));
    }
    if (o.faults.any()) {
      injector_.emplace(o.faults, DeriveSeed(m.seed, kFaultStream), o.depth.rate_hz);
      if (o.faults.wind.on) vehicle_.SetWind(injector_->wind_mps(), injector_->wind_drag());
    }
    previous_ = vehicle_.state();
    m.min_clearance_m = world.Distance(vehicle_.state().position);
  }

  // Frame k's faults (none without SimOptions::faults), for the steps that follow.
  void Inject(int k, double t) {
    marks_ = FaultMarks{};
    if (injector_) inject_ = injector_->Next(k, t);
  }

  double FrameTime(int k) const { return k * dt_; }

  // Step 1, sensing: the feature camera observes the landmarks at the true pose and motion,
  // the IMU gives the relative motion since the previous frame (none at frame 0), and the VIO
  // estimates the pose from both.
  struct Sensing {
    FeatureFrame features;
    VioEstimate estimate;
  };
  Sensing Sense(int k, double t) {
    const core::FlatState& state = vehicle_.state();
    Sensing s;
    s.features = ObserveFeatures(world_, o_.features, PoseSampleOf(state, t), sensor_rng_);
    if (inject_.starve) {
      Mark(FaultClass::kStarve);
      if (static_cast<int>(s.features.observations.size()) > inject_.starve_keep)
        s.features.observations.resize(static_cast<std::size_t>(inject_.starve_keep));
    }
    const ImuMeasurement imu = k == 0 ? ImuMeasurement() : SimulateImu(previous_, state, o_.vio.imu, imu_rng_);
    previous_ = state;
    if (inject_.vio_lost) {
      Mark(FaultClass::kVioReset);
      s.estimate = vio_.DeadReckon(s.features, imu);
      return s;
    }
    if (inject_.vio_restart) vio_.Restart();
    s.estimate = vio_.Process(s.features, imu);
    if (inject_.vio_jump) {
      Mark(FaultClass::kVioJump);
      vio_.Shift(inject_.jump_m, inject_.jump_yaw_rad);
      s.estimate = vio_.last();
    }
    return s;
  }

  // The frame's record (without the plan status), counted into the metrics: the frame, its
  // features, pos_std and estimation error, and whether the vehicle is at rest.
  FrameRecord Record(double t, const Sensing& s) {
    const core::FlatState& state = vehicle_.state();
    const VioEstimate& est = s.estimate;
    FrameRecord rec;
    rec.t = t;
    rec.p_true = state.position;
    rec.p_est = est.p_WB;
    rec.R_true = state.R_WB;
    rec.R_est = est.R_WB;
    rec.yaw_true = state.yaw;
    rec.yaw_est = est.yaw;
    rec.features_in_fov = static_cast<int>(s.features.observations.size());
    rec.tracked = est.tracked;
    rec.map_size = est.map_size;
    rec.has_pos_std = est.has_pos_std;
    rec.pos_std_m = est.has_pos_std ? est.PosStdMean() : kNaN;
    rec.omega = state.omega;
    rec.angular_velocity = state.omega.norm();
    rec.speed = state.velocity.norm();
    rec.vio = est.status;

    RunMetrics& m = result_.metrics;
    rec.path_length_m = m.path_length_m;
    ++m.frames;
    features_sum_ += rec.features_in_fov;
    if (est.has_pos_std) {
      pos_std_sum_ += rec.pos_std_m;
      ++pos_std_frames_;
    }
    if (est.status == VioStatus::kLost) ++m.lost_frames;
    const double error = (est.p_WB - state.position).norm();
    m.final_pos_error_m = error;
    m.max_pos_error_m = std::max(m.max_pos_error_m, error);
    squared_error_sum_ += error * error;
    m.flight_time_s = t;
    m.final_goal_distance_m = (state.position - world_.goal).norm();
    // Turning in place (a way out that changes the view) is not resting.
    if (state.velocity.norm() >= o_.stall_speed_m_s || state.omega.norm() >= o_.stall_turn_rad_s) {
      resting_ = false;
    } else if (!resting_) {
      resting_ = true;
      rest_ = {t, m.path_length_m, angular_integral_};
    }
    return rec;
  }

  // Step 2, the end of the run: true when it ends at this frame, with the reason in the
  // metrics. A stall's flight metrics go back to where its rest began.
  bool Ends(double t, const VioEstimate& est) {
    RunMetrics& m = result_.metrics;
    if (est.status == VioStatus::kFailed) {
      m.vio_failure = true;
      m.end_reason = EndReason::kVioFailure;
    } else if ((est.p_WB - world_.goal).norm() <= o_.goal_tolerance_m) {
      m.goal_reached = true;
      m.end_reason = EndReason::kGoal;
    } else if (o_.stall_s > 0.0 && resting_ && t - rest_.since >= o_.stall_s - 1e-9) {
      m.end_reason = EndReason::kStalled;
      m.flight_time_s = rest_.since;
      m.path_length_m = rest_.path_length;
      angular_integral_ = rest_.angular_integral;
    } else if (t >= o_.max_duration_s) {
      m.end_reason = EndReason::kTimeout;
    } else {
      return false;
    }
    return true;
  }

  // Step 3, the plan request: the depth image rendered at the true pose, and otherwise only
  // what the real system has, in the VIO's frame.
  PlanRequest Request(int k, double t, const VioEstimate& est) const {
    const core::FlatState& state = vehicle_.state();
    const std::uint64_t seed = result_.metrics.seed;
    PlanRequest req;
    req.frame = k;
    req.time_s = t;
    const Mat3 R_WC = state.R_WB * o_.depth.camera.R_BC;
    const Vec3 t_WC = state.position + state.R_WB * o_.depth.camera.t_BC;
    DepthFrame depth = RenderDepth(world_, o_.depth, R_WC, t_WC, DeriveSeed(DeriveSeed(seed, kDepthStream), k));
    if (inject_.depth_blind) {
      // Holes before the depth policy, as the sensor's own invalid pixels.
      const bool all = inject_.blind_fraction >= 1.0;
      for (std::size_t i = 0; i < depth.metres.size(); ++i)
        if (all || HashUniform(inject_.blind_key, i) < inject_.blind_fraction) depth.metres[i] = 0.0f;
    }
    req.depth = depth.ToDepthImage(o_.depth_policy);
    req.depth_camera = o_.depth.camera;
    req.vio_camera = o_.features.camera;
    req.estimated_state.p = est.p_WB;
    req.estimated_state.v = est.v_W;
    req.estimated_state.a = est.a_W;
    req.estimated_state.R_WB = est.R_WB;
    req.estimated_yaw = est.yaw;
    req.vio_lost = est.status != VioStatus::kTracking;
    req.position_std_m = est.has_pos_std ? est.PosStdMean() : kNaN;
    req.goal = world_.goal;
    req.vio_landmarks = vio_.Landmarks();
    req.k_perc = o_.k_perc;
    req.yaw_hold_radius = o_.yaw_hold_radius_m;
    req.yaw_mode = o_.yaw_mode;
    // The planner's session plans frame k with FrameSeed(req.seed, k) = DeriveSeed(req.seed, k).
    req.seed = DeriveSeed(seed, kPlannerStream);
    return req;
  }

  // Whether the planner is called at frame k: not when an injected depth_drop lost the frame
  // ("dropped") or the planner is still on a late plan ("busy"); those frames are marked.
  bool Plans(int k, FrameRecord* rec) {
    const bool busy = k < busy_until_;
    if (inject_.depth_drop) Mark(FaultClass::kDepthDrop);
    if (busy) Mark(FaultClass::kLatency);
    if (!inject_.depth_drop && !busy) return true;
    rec->plan_status = inject_.depth_drop ? "dropped" : "busy";
    ++result_.metrics.unplanned_frames;
    return false;
  }

  // Step 4, the plan: the planner's answer to the request; a new trajectory goes to the
  // vehicle, otherwise it keeps flying the incumbent. The status goes into the record, the
  // outcome into the counts. An injected latency adds its frames to latency_frames and keeps
  // the planner busy until the plan arrives.
  Status Plan(int k, const PlanRequest& req, const VioEstimate& est, FrameRecord* rec) {
    if (inject_.depth_blind) Mark(FaultClass::kDepthBlind);
    const int late = inject_.late_frames;
    if (late > 0) {
      Mark(FaultClass::kLatency);
      busy_until_ = k + late;
    }
    PlanResult plan;
    try {
      plan = planner_(req);
    } catch (const std::exception& e) {
      return Status::Internal(std::string("planner: threw at frame ") + std::to_string(k) + ": " + e.what());
    } catch (...) {
      return Status::Internal("planner: threw at frame " + std::to_string(k));
    }
    rec->plan_status = plan.status.empty() ? (plan.ok ? "ok" : "no_solution") : plan.status;
    rec->response = plan.response;
    if (plan.ok) {
      if (!(plan.trajectory.duration() > 0.0) || (plan.trajectory.Position(0.0) - est.p_WB).norm() > 1e-6)
        return Status::Internal("planner: the trajectory of frame " + std::to_string(k) +
                                " must start at estimated_state.p and last > 0 s");
      const int delay = o_.latency_frames + late;
      if (delay == 0) {
        vehicle_.Follow(plan.trajectory, YawRule(), est.R_WB, plan.yaw);
      } else {
        pending_.push_back({k, k + delay, std::move(plan.trajectory), est.R_WB, vehicle_.state().R_WB,
                            plan.yaw});
      }
    }
    result_.metrics.plans.Add(OutcomeOf(plan));
    return Status::Ok();
  }

  // After step 4: an injected gust pushes the vehicle.
  void Gust() {
    if (!inject_.gust) return;
    Mark(FaultClass::kGust);
    vehicle_.Push(inject_.gust_mps);
  }

  // Step 5, flying to the next frame in o.substeps steps, each checked against the true
  // geometry: true when the vehicle collided (which ends the run).
  bool FlyToNextFrame(double t) {
    RunMetrics& m = result_.metrics;
    for (int s = 1; s <= o_.substeps; ++s) {
      const Vec3 before = vehicle_.state().position;
      vehicle_.AdvanceTo(t + s * step_);
      const core::FlatState& now = vehicle_.state();
      m.path_length_m += (now.position - before).norm();
      angular_integral_ += now.omega.norm() * step_;
      const double clearance = world_.Distance(now.position);
      m.min_clearance_m = std::min(m.min_clearance_m, clearance);
      if (clearance <= o_.radius_true_m) {
        m.collision = true;
        m.end_reason = EndReason::kCollision;
        m.flight_time_s = t + s * step_;
        return true;
      }
    }
    return false;
  }

  // With planning latency: the plans whose time has come at frame k start now.
  void ApplyPending(int k) {
    while (!pending_.empty() && pending_.front().frame <= k) {
      const Pending& p = pending_.front();
      vehicle_.Follow(p.trajectory, YawRule(), p.R_WB_est, p.R_WB_true, (k - p.planned_at) * dt_, p.aware_yaw);
      pending_.pop_front();
    }
  }

  // The frame's record, with the faults that acted at it.
  void Keep(FrameRecord rec) {
    if (injector_) {
      rec.injected = FaultNames(marks_);
      result_.metrics.injected.Add(marks_);
    }
    result_.frames.push_back(std::move(rec));
  }

  // The yaw rule the vehicle flies: the one it asked the planner to plan with.
  core::YawPolicy YawRule() const {
    core::YawPolicy yaw = core::FaceGoal(world_.goal, o_.yaw_hold_radius_m);
    yaw.mode = o_.yaw_mode;
    return yaw;
  }

  // The run's means, once it has ended.
  RunResult Finish() && {
    RunMetrics& m = result_.metrics;
    m.mean_features_in_fov = features_sum_ / m.frames;
    m.mean_pos_std_m = pos_std_frames_ > 0 ? pos_std_sum_ / pos_std_frames_ : kNaN;
    m.rms_pos_error_m = std::sqrt(squared_error_sum_ / m.frames);
    m.mean_angular_velocity_rad_s = m.flight_time_s > 0.0 ? angular_integral_ / m.flight_time_s : 0.0;
    m.mean_speed_m_s = m.flight_time_s > 0.0 ? m.path_length_m / m.flight_time_s : 0.0;
    return std::move(result_);
  }

 private:
  // A rest that may become a stall: when it began and the flight metrics at that moment.
  struct Rest {
    double since = 0.0, path_length = 0.0, angular_integral = 0.0;
  };
  // A plan waiting out the latency: the frame it was planned at and the one it starts at, and
  // the estimated and true attitudes of the frame it was planned at (its frame's yaw offset).
  struct Pending {
    int planned_at = 0;
    int frame = 0;
    core::Trajectory trajectory;
    Mat3 R_WB_est, R_WB_true;
    AwareYaw aware_yaw;  // PlanResult::yaw
  };

  const World& world_;
  const SimOptions& o_;
  const PlannerFn& planner_;
  Vehicle vehicle_;
  Vio vio_;
  const double dt_, step_;
  Rng sensor_rng_, imu_rng_;
  core::FlatState previous_;  // the true state at the previous frame, for the IMU
  RunResult result_;
  double angular_integral_ = 0.0, pos_std_sum_ = 0.0, features_sum_ = 0.0, squared_error_sum_ = 0.0;
  int pos_std_frames_ = 0;
  bool resting_ = true;
  Rest rest_;
  std::deque<Pending> pending_;
  // Faults: the injector (only with SimOptions::faults), this frame's draw and what acted, and
  // the frame before which the planner is busy with a late plan.
  void Mark(FaultClass c) { marks_[static_cast<int>(c)] = true; }
  std::optional<FaultInjector> injector_;
  FrameInjection inject_;
  FaultMarks marks_{};
  int busy_until_ = -1;
};

}  // namespace

PlanOutcome OutcomeOf(const PlanResult& r) {
  if (r.ok) {
    if (r.status.empty() || r.status == "ok") return PlanOutcome::kNewPlan;
    if (r.status == "braking") return PlanOutcome::kBraking;
    return PlanOutcome::kOther;
  }
  if (r.status == "kept") return PlanOutcome::kIncumbentKept;
  if (r.status.empty() || r.status == "no_solution") return PlanOutcome::kNoSolution;
  return PlanOutcome::kOther;
}

const char* ToString(PlanOutcome o) {
  switch (o) {
    case PlanOutcome::kNewPlan: return "new_plan";
    case PlanOutcome::kBraking: return "braking";
    case PlanOutcome::kIncumbentKept: return "incumbent_kept";
    case PlanOutcome::kNoSolution: return "no_solution";
    case PlanOutcome::kOther: return "other";
  }
  return "?";
}

void PlanCounts::Add(PlanOutcome o) {
  switch (o) {
    case PlanOutcome::kNewPlan: ++new_plan; return;
    case PlanOutcome::kBraking: ++braking; return;
    case PlanOutcome::kIncumbentKept: ++incumbent_kept; return;
    case PlanOutcome::kNoSolution: ++no_solution; return;
    case PlanOutcome::kOther: ++other; return;
  }
}

PlanCounts& PlanCounts::operator+=(const PlanCounts& c) {
  new_plan += c.new_plan;
  braking += c.braking;
  incumbent_kept += c.incumbent_kept;
  no_solution += c.no_solution;
  other += c.other;
  return *this;
}

Expected<RunResult> RunOnce(const World& world, const SimOptions& o, const PlannerFn& planner, int run) {
  if (!world.built()) return Status::InvalidArgument("world " + world.name() + ": not built");
  if (!planner) return Status::InvalidArgument("planner: no planner function given");
  Flight flight(world, o, planner, run);
  for (int k = 0;; ++k) {
    const double t = flight.FrameTime(k);
    flight.ApplyPending(k);
    flight.Inject(k, t);
    const Flight::Sensing sensing = flight.Sense(k, t);
    FrameRecord rec = flight.Record(t, sensing);
    if (flight.Ends(t, sensing.estimate)) {
      flight.Keep(std::move(rec));
      break;
    }
    if (flight.Plans(k, &rec)) {
      const Status planned = flight.Plan(k, flight.Request(k, t, sensing.estimate), sensing.estimate, &rec);
      if (!planned.ok()) return planned;
    }
    flight.Gust();
    flight.Keep(std::move(rec));
    if (flight.FlyToNextFrame(t)) break;
  }
  return std::move(flight).Finish();
}

SimSummary Summarize(const std::vector<RunResult>& runs) {
  SimSummary s;
  s.runs = static_cast<int>(runs.size());
  double e = 0.0, rms = 0.0, sd = 0.0, w = 0.0, f = 0.0, v = 0.0, g = 0.0;
  int sd_runs = 0;
  for (const RunResult& r : runs) {
    const RunMetrics& m = r.metrics;
    s.vio_failures += m.vio_failure ? 1 : 0;
    s.collisions += m.collision ? 1 : 0;
    s.goal_reached += m.goal_reached ? 1 : 0;
    s.stalled += m.end_reason == EndReason::kStalled ? 1 : 0;
    s.plans += m.plans;
    s.unplanned_frames += m.unplanned_frames;
    s.injected += m.injected;
    if (m.vio_failure) continue;
    ++s.runs_in_means;
    e += m.final_pos_error_m;
    rms += m.rms_pos_error_m;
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
  s.mean_rms_pos_error_m = n > 0 ? rms / n : kNaN;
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
