// The planner configuration (its options and profiles: planner_options.h) and the camera, and
// their JSON form (SPEC §9). The `cost` command's scenario is cost_scenario.h.
//
// Every parser returns Expected<T>; its error names the field, e.g. "planner.v_max: must be
// in (0, 100], got -1". Unknown fields are errors too, so that a typo does not silently fall
// back to a default. Every size and magnitude is bounded (limits.h, docs/decisions.md
// "Limits"). See docs/input_formats.md for which fields are required.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "paplan/core/camera.h"
#include "paplan/core/candidate_sampler.h"
#include "paplan/core/depth_image.h"
#include "paplan/core/feasibility.h"
#include "paplan/core/flatness.h"
#include "paplan/core/frame_memory.h"
#include "paplan/core/status.h"

namespace paplan::core {

inline constexpr double kFrameRateHz = 15.0;
inline constexpr double kFramePeriodS = 1.0 / kFrameRateHz;  // s, between depth frames (SPEC §10)

// What checks the part of a trajectory that the frame's pyramids and mesh leave out (nearer
// than min_check_depth): the frame memory (frame_memory.h, docs/safety.md "Cleared"),
// or nothing, as RAPPIDS does (for comparison only: it lets a trajectory pass beside an
// obstacle that the camera no longer sees).
enum class BlindZone { kMemory, kUnchecked };
const char* ToString(BlindZone b);
bool ParseBlindZone(const std::string& s, BlindZone* out);

struct PerceptionConfig {
  double sample_dt = 1.0 / kFrameRateHz;  // s, Δt between cost samples
  int min_visible_features = 6;
};

// The named profiles (SPEC §10): the configuration a PlannerConfig starts from, before any
// explicit option (planner_options.h).
//   kFlight: the default of every entry point: kPaper plus the settings measured to fly best in
//            closed loop (the table in planner_options.cc, docs/configuration.md).
//   kPaper:  SPEC §10's table exactly, with the extensions' neutral values: the paper's planner.
enum class Profile : std::uint8_t { kFlight, kPaper };
const char* ToString(Profile p);
bool ParseProfile(const std::string& s, Profile* out);

// The planner's configuration. The member initializers below are the `paper` profile; the
// default constructor gives the `flight` profile (the paper's values with the flight table's
// overrides applied, planner_options.cc), PlannerConfig(Profile::kPaper) the paper's.
struct PlannerConfig {
  PlannerConfig();  // the flight profile
  explicit PlannerConfig(Profile profile);

  Profile profile = Profile::kPaper;  // the profile these values started from
  double k_perc = 100.0;
  std::uint64_t seed = 0;
  int threads = 0;            // 0: all cores
  long long candidates = 0;   // > 0: deterministic mode with this many candidates
  double budget_ms = 0.0;     // > 0: budget mode; 0 with candidates == 0: the frame default
  bool prune = true;          // the exact §7 speed-cost bound
  bool safety_net = true;     // verify the choice with Embree before returning it (SPEC §5)
  double radius_true = 0.26, radius_plan = 0.46;  // m
  double min_check_depth = 1.0;                   // m
  DepthPolicy depth;
  InputLimits limits;
  double v_max = 5.0;                  // m/s
  // The tilt limit (core::WithinTiltLimit): the thrust direction stays within tilt_max_deg of
  // vertical along every candidate. 90°: no limit.
  double tilt_max_deg = 90.0;          // degrees
  double tilt_max_rad() const { return tilt_max_deg >= 90.0 ? 0.5 * kPi : tilt_max_deg * kPi / 180.0; }
  bool has_floor = false;
  double z_floor = 0.0;                // m, only when has_floor
  SamplingRange sampling;
  PerceptionConfig perception;
  double yaw_hold_radius = kDefaultYawHoldRadius;  // m
  YawMode yaw_mode = YawMode::kFaceGoal;           // the yaw rule (yaw_policy.h)
  // kAware (the yaw as a decision variable, docs/scheduler.md "The yaw as a decision
  // variable"): each candidate's end yaw is drawn uniformly within ±yaw_spread of facing the
  // goal from its end point, and a candidate whose yaw would turn faster than yaw_rate_max
  // (its peak 1.875 |Δ|/T) is infeasible.
  double yaw_spread = 0.3;      // rad (17°)
  double yaw_rate_max = 1.5;    // rad/s
  double goal_tolerance = 0.3;                     // m
  // When the goal is within sampling.depth_max of the vehicle, the first batch's first
  // goal_candidates lanes end at the goal itself (T evenly over T_range) instead of at sampled
  // points: RAPPIDS's samples alone rarely end within the goal tolerance (docs/decisions.md).
  int goal_candidates = 8;
  // A second opinion for the pyramids' conservative rejections (docs/scheduler.md): after the
  // search, up to this many of the colliding candidates with the lowest c_speed that could still
  // win are checked on the frame's Embree mesh, and those it verifies are scored and may be
  // chosen. 0 turns it off (the paper profile); it needs the safety net's mesh (safety_net).
  int rescue_candidates = 0;
  BlindZone blind_zone = BlindZone::kMemory;
  // At rest with nothing free, turn in place (aware), back off, step aside, go back along the
  // flown path or climb, into space the memory saw free (docs/scheduler.md, rule 7), instead of
  // hovering.
  bool way_out = true;
  FrameMemoryConfig memory;  // see memory_config()
  // Room to rest (docs/scheduler.md, "Room to rest"): a candidate whose end point (where it
  // comes to rest) has a surface of the frame within radius_plan + rest_clearance costs
  // rest_cost more, c_tot = k_perc c_perc + c_speed + rest_cost [tight]. A vehicle that stops
  // close to a trunk has nothing left that the memory can clear round it; one that stops with
  // room can still back off, step aside or see past it. 0 turns it off (the paper profile).
  double rest_clearance = 0.0;  // m
  double rest_cost = 10.0;      // m/s, the units of c_speed
  // Faults (docs/safety.md, "Faults in flight"); the same in both profiles.
  // A state further than off_track_m or off_track_mps from the incumbent at the frame's time
  // (a gust, a tracking error, a VIO jump) is off track: the rest is re-planned from the state,
  // and the jump ages the frame memory (FrameMemory::AddJump).
  double off_track_m = 0.15;    // m
  double off_track_mps = 0.5;   // m/s
  double frame_gap_s = 0.2;     // s: a frame later than this after the last one reports a gap
  // The estimate is lost (hold) when FrameData::position_std_m is above this. m.
  double vio_max_std_m = 0.5;
  // Fewer valid depth pixels than this fraction of the image: the frame is blind and clears
  // nothing itself (its invalid pixels are taken as occupied whatever the depth policy).
  double min_valid_depth = 0.02;
  // Every collision-free candidate perception-degenerate (feature starvation): rank them
  // without perception (k_perc 0) rather than choose none.
  bool starved_fallback = true;

  // The frame memory's configuration, its launch ball cut at z_floor when there is one.
  FrameMemoryConfig memory_config() const {
    FrameMemoryConfig m = memory;
    m.has_floor = has_floor;
    m.z_floor = z_floor;
    m.radius_true = radius_true;
    return m;
  }

  // The frame's yaw policy: yaw_mode towards `goal`, with yaw_hold_radius.
  YawPolicy yaw_policy(const Vec3& goal) const {
    YawPolicy p = FaceGoal(goal, yaw_hold_radius);
    p.mode = yaw_mode;
    return p;
  }
};

Expected<Camera> ParseCamera(const nlohmann::json& j, const std::string& path = "camera");
Expected<PerceptionConfig> ParsePerception(const nlohmann::json& j, const std::string& path = "perception");
Expected<PlannerConfig> ParsePlannerConfig(const nlohmann::json& j, const std::string& path = "planner");
Expected<std::vector<Vec3>> ParseFeatures(const nlohmann::json& j, const std::string& path = "features");

}  // namespace paplan::core
