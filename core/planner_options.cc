// The planner's options and profiles (planner_options.h), and the `planner` object's reader
// (config.h's ParsePlannerConfig), which reads every option through the table. Their text
// forms (flags, the configuration reference) are planner_options_text.cc.
#include "paplan/core/planner_options.h"

#include <cmath>
#include <sstream>

#include "paplan/core/json_reader.h"
#include "paplan/core/limits.h"

namespace paplan::core {

namespace {

using nlohmann::json;

// One table row. get and set are captureless lambdas (function pointers).
PlannerOption Option(const char* name, OptionKind kind, double min, double max, const char* unit, const char* source,
                     const char* help, json (*get)(const PlannerConfig&), void (*set)(PlannerConfig&, const json&)) {
  PlannerOption o;
  o.name = name;
  o.kind = kind;
  o.min = min;
  o.max = max;
  o.unit = unit;
  o.source = source;
  o.help = help;
  o.get = get;
  o.set = set;
  return o;
}

PlannerOption Positive(PlannerOption o) {
  o.min_open = true;
  return o;
}
PlannerOption Nullable(PlannerOption o) {
  o.nullable = true;
  return o;
}
PlannerOption Choice(PlannerOption o, std::vector<std::string> choices) {
  o.choices = std::move(choices);
  return o;
}

constexpr OptionKind kNum = OptionKind::kNumber, kInt = OptionKind::kInteger, kBool = OptionKind::kBool,
                     kStr = OptionKind::kChoice, kRng = OptionKind::kRange;

std::vector<PlannerOption> MakeOptions() {
  namespace L = limits;
  std::vector<PlannerOption> t;
  // Mode and selection (SPEC §7–8).
  t.push_back(Option("k_perc", kNum, 0.0, L::kMaxKPerc, "", "SPEC §7",
                     "The perception weight: c_tot = k_perc c_perc + c_speed. 0 is the perception-agnostic RAPPIDS "
                     "baseline.",
                     [](const PlannerConfig& c) -> json { return c.k_perc; },
                     [](PlannerConfig& c, const json& v) { c.k_perc = v.get<double>(); }));
  PlannerOption seed = Option("seed", OptionKind::kSeed, 0.0, 0.0, "", "SPEC §2",
                              "The seed of the candidate draws. A session plans frame k with the seed FrameSeed(seed, "
                              "k); `paplan plan` plans with the seed itself.",
                              [](const PlannerConfig& c) -> json { return c.seed; },
                              [](PlannerConfig& c, const json& v) { c.seed = v.get<std::uint64_t>(); });
  t.push_back(seed);
  t.push_back(Option("threads", kInt, 0, static_cast<double>(L::kMaxThreads), "", "SPEC §8",
                     "Worker threads; 0: all cores.", [](const PlannerConfig& c) -> json { return c.threads; },
                     [](PlannerConfig& c, const json& v) { c.threads = v.get<int>(); }));
  t.push_back(Nullable(Option("candidates", kInt, 1, static_cast<double>(L::kMaxPlanCandidates), "", "SPEC §8",
                              "Deterministic mode with this many candidates per frame; null: budget mode.",
                              [](const PlannerConfig& c) -> json { return c.candidates > 0 ? json(c.candidates) : json(); },
                              [](PlannerConfig& c, const json& v) { c.candidates = v.is_null() ? 0 : v.get<long long>(); })));
  t.push_back(Positive(Nullable(Option(
      "budget_ms", kNum, 0.0, L::kMaxBudgetMs, "ms", "SPEC §8",
      "Budget mode's frame budget; null: the frame period (1/15 s). Not with candidates.",
      [](const PlannerConfig& c) -> json { return c.budget_ms > 0.0 ? json(c.budget_ms) : json(); },
      [](PlannerConfig& c, const json& v) { c.budget_ms = v.is_null() ? 0.0 : v.get<double>(); }))));
  t.push_back(Option("prune", kBool, 0, 0, "", "SPEC §7", "The exact speed-cost bound.",
                     [](const PlannerConfig& c) -> json { return c.prune; },
                     [](PlannerConfig& c, const json& v) { c.prune = v.get<bool>(); }));
  // Collision (SPEC §5).
  t.push_back(Option("safety_net", kBool, 0, 0, "", "SPEC §5",
                     "Verify the choice with Embree on the frame's depth mesh before returning it.",
                     [](const PlannerConfig& c) -> json { return c.safety_net; },
                     [](PlannerConfig& c, const json& v) { c.safety_net = v.get<bool>(); }));
  t.push_back(Option("radius_true", kNum, L::kMinRadius, L::kMaxRadius, "m", "SPEC §5", "The vehicle's true radius.",
                     [](const PlannerConfig& c) -> json { return c.radius_true; },
                     [](PlannerConfig& c, const json& v) { c.radius_true = v.get<double>(); }));
  t.push_back(Option("radius_plan", kNum, L::kMinRadius, L::kMaxRadius, "m", "SPEC §5",
                     "The planning radius the pyramids keep clear (>= radius_true).",
                     [](const PlannerConfig& c) -> json { return c.radius_plan; },
                     [](PlannerConfig& c, const json& v) { c.radius_plan = v.get<double>(); }));
  t.push_back(Positive(Option("min_check_depth", kNum, 0.0, L::kMaxDepth, "m", "SPEC §5",
                              "Trajectory parts nearer than this are left to the frame memory (blind_zone).",
                              [](const PlannerConfig& c) -> json { return c.min_check_depth; },
                              [](PlannerConfig& c, const json& v) { c.min_check_depth = v.get<double>(); })));
  t.push_back(Choice(Option("invalid_depth", kStr, 0, 0, "", "SPEC §5",
                            "What an invalid depth pixel is: an obstacle at invalid_depth_m (occupied), an obstacle at "
                            "max_range_m (max_range), or free space (free: RAPPIDS's unsafe choice, for comparison).",
                            [](const PlannerConfig& c) -> json { return ToString(c.depth.invalid); },
                            [](PlannerConfig& c, const json& v) {
                              ParseInvalidDepthPolicy(v.get<std::string>(), &c.depth.invalid);
                            }),
                     {"occupied", "max_range", "free"}));
  t.push_back(Positive(Option("invalid_depth_m", kNum, 0.0, L::kMaxDepth, "m", "SPEC §5",
                              "The depth of an invalid pixel under invalid_depth occupied.",
                              [](const PlannerConfig& c) -> json { return c.depth.invalid_depth_m; },
                              [](PlannerConfig& c, const json& v) { c.depth.invalid_depth_m = v.get<double>(); })));
  t.push_back(Positive(Option("max_range_m", kNum, 0.0, L::kMaxDepth, "m", "SPEC §5",
                              "The depth of an invalid pixel under invalid_depth max_range.",
                              [](const PlannerConfig& c) -> json { return c.depth.max_range_m; },
                              [](PlannerConfig& c, const json& v) { c.depth.max_range_m = v.get<double>(); })));
  t.push_back(Choice(Option("blind_zone", kStr, 0, 0, "", "extension",
                            "What checks the part of a trajectory nearer than min_check_depth: the frame memory, or "
                            "nothing (RAPPIDS, for comparison).",
                            [](const PlannerConfig& c) -> json { return ToString(c.blind_zone); },
                            [](PlannerConfig& c, const json& v) { ParseBlindZone(v.get<std::string>(), &c.blind_zone); }),
                     {"memory", "unchecked"}));
  // Feasibility (SPEC §4).
  t.push_back(Option("f_min", kNum, 0.0, L::kMaxAcceleration, "m/s²", "SPEC §4", "The least mass-normalised thrust.",
                     [](const PlannerConfig& c) -> json { return c.limits.f_min; },
                     [](PlannerConfig& c, const json& v) { c.limits.f_min = v.get<double>(); }));
  t.push_back(Option("f_max", kNum, 0.0, L::kMaxAcceleration, "m/s²", "SPEC §4",
                     "The greatest mass-normalised thrust (> f_min).",
                     [](const PlannerConfig& c) -> json { return c.limits.f_max; },
                     [](PlannerConfig& c, const json& v) { c.limits.f_max = v.get<double>(); }));
  t.push_back(Positive(Option("w_max", kNum, 0.0, L::kMaxBodyRate, "rad/s", "SPEC §4", "The bound on the body rate.",
                              [](const PlannerConfig& c) -> json { return c.limits.w_max; },
                              [](PlannerConfig& c, const json& v) { c.limits.w_max = v.get<double>(); })));
  t.push_back(Positive(Option("v_max", kNum, 0.0, L::kMaxVelocity, "m/s", "SPEC §4", "The speed limit.",
                              [](const PlannerConfig& c) -> json { return c.v_max; },
                              [](PlannerConfig& c, const json& v) { c.v_max = v.get<double>(); })));
  t.push_back(Positive(Option("tilt_max_deg", kNum, 0.0, 90.0, "°", "extension",
                              "The tilt limit: the thrust stays within this angle of vertical along every candidate; "
                              "90: none.",
                              [](const PlannerConfig& c) -> json { return c.tilt_max_deg; },
                              [](PlannerConfig& c, const json& v) { c.tilt_max_deg = v.get<double>(); })));
  t.push_back(Nullable(Option("z_floor", kNum, -L::kMaxPosition, L::kMaxPosition, "m", "extension",
                              "A floor: every candidate stays above this height (world z); null: none.",
                              [](const PlannerConfig& c) -> json { return c.has_floor ? json(c.z_floor) : json(); },
                              [](PlannerConfig& c, const json& v) {
                                c.has_floor = !v.is_null();
                                c.z_floor = v.is_null() ? 0.0 : v.get<double>();
                              })));
  // Sampling (SPEC §2).
  t.push_back(Option("depth_range", kRng, 1e-6, L::kMaxDepth, "m", "SPEC §2",
                     "The depths that end points are drawn at, along their pixel's ray.",
                     [](const PlannerConfig& c) -> json { return json::array({c.sampling.depth_min, c.sampling.depth_max}); },
                     [](PlannerConfig& c, const json& v) {
                       c.sampling.depth_min = v[0].get<double>();
                       c.sampling.depth_max = v[1].get<double>();
                     }));
  t.push_back(Option("T_range", kRng, 1e-3, L::kMaxDuration, "s", "SPEC §2", "The candidates' durations.",
                     [](const PlannerConfig& c) -> json { return json::array({c.sampling.T_min, c.sampling.T_max}); },
                     [](PlannerConfig& c, const json& v) {
                       c.sampling.T_min = v[0].get<double>();
                       c.sampling.T_max = v[1].get<double>();
                     }));
  t.push_back(Option("edge_margin_px", kNum, 0.0, static_cast<double>(L::kMaxImageWidth), "px", "extension",
                     "Pixels kept clear at each image border when drawing end points.",
                     [](const PlannerConfig& c) -> json { return c.sampling.edge_margin_px; },
                     [](PlannerConfig& c, const json& v) { c.sampling.edge_margin_px = v.get<double>(); }));
  t.push_back(Choice(Option("sampling_attitude", kStr, 0, 0, "", "extension",
                            "End points are deprojected at the body's attitude (body, SPEC §2) or with its roll and "
                            "pitch removed (level).",
                            [](const PlannerConfig& c) -> json { return ToString(c.sampling.attitude); },
                            [](PlannerConfig& c, const json& v) {
                              ParseSamplingAttitude(v.get<std::string>(), &c.sampling.attitude);
                            }),
                     {"body", "level"}));
  t.push_back(Option("altitude_band", kNum, 0.0, L::kMaxPosition, "m", "extension",
                     "End points are drawn within this height of the goal's; 0: no band.",
                     [](const PlannerConfig& c) -> json { return c.sampling.altitude_band; },
                     [](PlannerConfig& c, const json& v) { c.sampling.altitude_band = v.get<double>(); }));
  t.push_back(Option("goal_candidates", kInt, 0, 64, "", "extension",
                     "Candidates of the first batch that end at the goal itself once it is within reach.",
                     [](const PlannerConfig& c) -> json { return c.goal_candidates; },
                     [](PlannerConfig& c, const json& v) { c.goal_candidates = v.get<int>(); }));
  // Perception (SPEC §6).
  t.push_back(Positive(Option("sample_dt", kNum, 0.0, L::kMaxDuration, "s", "SPEC §6",
                              "The time between the perception cost's samples.",
                              [](const PlannerConfig& c) -> json { return c.perception.sample_dt; },
                              [](PlannerConfig& c, const json& v) { c.perception.sample_dt = v.get<double>(); })));
  t.push_back(Option("min_visible_features", kInt, 1, static_cast<double>(L::kMaxFeatures), "", "SPEC §6",
                     "A sample with fewer visible features makes its candidate perception-degenerate.",
                     [](const PlannerConfig& c) -> json { return c.perception.min_visible_features; },
                     [](PlannerConfig& c, const json& v) { c.perception.min_visible_features = v.get<int>(); }));
  // Yaw (SPEC §3 and the aware rule).
  t.push_back(Choice(Option("yaw_mode", kStr, 0, 0, "", "SPEC §3 (aware: extension)",
                            "The yaw rule: face the goal, face the velocity, or the end yaw as a decision variable "
                            "(aware).",
                            [](const PlannerConfig& c) -> json { return ToString(c.yaw_mode); },
                            [](PlannerConfig& c, const json& v) { ParseYawMode(v.get<std::string>(), &c.yaw_mode); }),
                     {"goal", "velocity", "aware"}));
  t.push_back(Option("yaw_hold_radius", kNum, 0.0, L::kMaxPosition, "m", "SPEC §3",
                     "Within this distance of the goal the yaw is held.",
                     [](const PlannerConfig& c) -> json { return c.yaw_hold_radius; },
                     [](PlannerConfig& c, const json& v) { c.yaw_hold_radius = v.get<double>(); }));
  t.push_back(Option("yaw_spread", kNum, 0.0, kPi, "rad", "extension",
                     "Under yaw_mode aware, end yaws are drawn within this angle of facing the goal (with k_perc 0 "
                     "they face it).",
                     [](const PlannerConfig& c) -> json { return c.yaw_spread; },
                     [](PlannerConfig& c, const json& v) { c.yaw_spread = v.get<double>(); }));
  t.push_back(Positive(Option("yaw_rate_max", kNum, 0.0, L::kMaxBodyRate, "rad/s", "extension",
                              "Under yaw_mode aware, the yaw rate limit (<= w_max).",
                              [](const PlannerConfig& c) -> json { return c.yaw_rate_max; },
                              [](PlannerConfig& c, const json& v) { c.yaw_rate_max = v.get<double>(); })));
  // Selection and the receding horizon (SPEC §7 and extensions).
  t.push_back(Positive(Option("goal_tolerance", kNum, 0.0, L::kMaxPosition, "m", "SPEC §10",
                              "The goal counts as reached within this distance.",
                              [](const PlannerConfig& c) -> json { return c.goal_tolerance; },
                              [](PlannerConfig& c, const json& v) { c.goal_tolerance = v.get<double>(); })));
  t.push_back(Option("rescue_candidates", kInt, 0, 1024, "", "extension",
                     "Colliding candidates given Embree's second opinion per frame (needs safety_net); 0: off.",
                     [](const PlannerConfig& c) -> json { return c.rescue_candidates; },
                     [](PlannerConfig& c, const json& v) { c.rescue_candidates = v.get<int>(); }));
  t.push_back(Option("rest_clearance", kNum, 0.0, L::kMaxPosition, "m", "extension",
                     "Room to rest: a candidate ending with a surface within radius_plan + this costs rest_cost more; "
                     "0: off.",
                     [](const PlannerConfig& c) -> json { return c.rest_clearance; },
                     [](PlannerConfig& c, const json& v) { c.rest_clearance = v.get<double>(); }));
  t.push_back(Option("rest_cost", kNum, 0.0, L::kMaxVelocity, "m/s", "extension",
                     "What a tight rest (and an end near a dead end) adds to c_tot, in c_speed's units.",
                     [](const PlannerConfig& c) -> json { return c.rest_cost; },
                     [](PlannerConfig& c, const json& v) { c.rest_cost = v.get<double>(); }));
  t.push_back(Option("way_out", kBool, 0, 0, "", "extension",
                     "At rest with nothing free, turn, back off, step aside, go back or climb into space the memory "
                     "saw free.",
                     [](const PlannerConfig& c) -> json { return c.way_out; },
                     [](PlannerConfig& c, const json& v) { c.way_out = v.get<bool>(); }));
  // The frame memory (core/frame_memory.h).
  t.push_back(Option("memory_frames", kInt, 0, static_cast<double>(L::kMaxMemoryFrames), "", "extension",
                     "Keyframes the frame memory keeps besides the current view.",
                     [](const PlannerConfig& c) -> json { return c.memory.frames; },
                     [](PlannerConfig& c, const json& v) { c.memory.frames = v.get<int>(); }));
  t.push_back(Positive(Option("memory_keyframe_m", kNum, 0.0, L::kMaxPosition, "m", "extension",
                              "Camera travel between the memory's keyframes.",
                              [](const PlannerConfig& c) -> json { return c.memory.keyframe_distance; },
                              [](PlannerConfig& c, const json& v) { c.memory.keyframe_distance = v.get<double>(); })));
  t.push_back(Option("memory_drift_per_m", kNum, 0.0, 1.0, "m/m", "extension",
                     "The bound on the estimate's drift per metre flown that the memory's balls shrink by.",
                     [](const PlannerConfig& c) -> json { return c.memory.drift_per_m; },
                     [](PlannerConfig& c, const json& v) { c.memory.drift_per_m = v.get<double>(); }));
  t.push_back(Option("memory_keep_cleared", kBool, 0, 0, "", "extension",
                     "Keep the chosen trajectories' cleared balls in the memory.",
                     [](const PlannerConfig& c) -> json { return c.memory.keep_cleared; },
                     [](PlannerConfig& c, const json& v) { c.memory.keep_cleared = v.get<bool>(); }));
  t.push_back(Option("launch_clearance", kNum, 0.0, L::kMaxPosition, "m", "extension",
                     "The free ball assumed round the first frame's position.",
                     [](const PlannerConfig& c) -> json { return c.memory.launch_clearance; },
                     [](PlannerConfig& c, const json& v) { c.memory.launch_clearance = v.get<double>(); }));
  // Faults in flight (docs/safety.md).
  t.push_back(Positive(Option("off_track_m", kNum, 0.0, L::kMaxPosition, "m", "extension",
                              "A state further than this from the incumbent at its time is off track: the rest is "
                              "re-planned from the state, and the jump ages the frame memory.",
                              [](const PlannerConfig& c) -> json { return c.off_track_m; },
                              [](PlannerConfig& c, const json& v) { c.off_track_m = v.get<double>(); })));
  t.push_back(Positive(Option("off_track_mps", kNum, 0.0, L::kMaxVelocity, "m/s", "extension",
                              "A velocity further than this from the incumbent's is off track (the rest re-planned).",
                              [](const PlannerConfig& c) -> json { return c.off_track_mps; },
                              [](PlannerConfig& c, const json& v) { c.off_track_mps = v.get<double>(); })));
  t.push_back(Positive(Option("frame_gap_s", kNum, 0.0, 3600.0, "s", "extension",
                              "A frame later than this after the last planned one reports a gap.",
                              [](const PlannerConfig& c) -> json { return c.frame_gap_s; },
                              [](PlannerConfig& c, const json& v) { c.frame_gap_s = v.get<double>(); })));
  t.push_back(Positive(Option("vio_max_std_m", kNum, 0.0, L::kMaxPosition, "m", "extension",
                              "An estimator position std above this is lost: stop and hold.",
                              [](const PlannerConfig& c) -> json { return c.vio_max_std_m; },
                              [](PlannerConfig& c, const json& v) { c.vio_max_std_m = v.get<double>(); })));
  t.push_back(Option("min_valid_depth", kNum, 0.0, 1.0, "", "extension",
                     "Fewer valid depth pixels than this fraction: the frame is blind, its holes taken as occupied.",
                     [](const PlannerConfig& c) -> json { return c.min_valid_depth; },
                     [](PlannerConfig& c, const json& v) { c.min_valid_depth = v.get<double>(); }));
  t.push_back(Option("starved_fallback", kBool, 0, 0, "", "extension",
                     "When every collision-free candidate is perception-degenerate, rank them without perception.",
                     [](const PlannerConfig& c) -> json { return c.starved_fallback; },
                     [](PlannerConfig& c, const json& v) { c.starved_fallback = v.get<bool>(); }));
  return t;
}

std::string JoinChoices(const std::vector<std::string>& c) {
  std::string s;
  for (std::size_t i = 0; i < c.size(); ++i) s += (i == 0 ? "" : i + 1 == c.size() ? " or " : ", ") + c[i];
  return s;
}

void Range2(const JsonObject& o, const char* key, double min_lo, double max_hi) {
  const auto& j = o.Array(key);
  if (j.size() != 2) o.Fail(key, "expected [min, max], got " + std::to_string(j.size()) + " elements");
  const double a = NumberAt(j[0], o.Field(key) + "[0]");
  const double b = NumberAt(j[1], o.Field(key) + "[1]");
  if (!(a >= min_lo) || !(b >= a) || !(b <= max_hi))
    o.Fail(key, "expected " + NumberText(min_lo) + " <= min <= max <= " + NumberText(max_hi) + ", got [" + NumberText(a) + ", " + NumberText(b) +
                    "]");
}

// The option's value in `o`, checked (FieldError naming the field), in its JSON form.
json ReadOption(const JsonObject& o, const PlannerOption& opt) {
  const char* key = opt.name.c_str();
  if (opt.nullable && o.Raw(key).is_null()) return nullptr;
  switch (opt.kind) {
    case OptionKind::kNumber:
      return opt.min_open ? o.PositiveNumber(key, 0.0, opt.max) : o.Number(key, 0.0, opt.min, opt.max);
    case OptionKind::kInteger:
      return o.Integer(key, 0, static_cast<long long>(opt.min), static_cast<long long>(opt.max));
    case OptionKind::kSeed: return o.Unsigned(key, 0);
    case OptionKind::kBool: return o.Bool(key, false);
    case OptionKind::kChoice: {
      const std::string s = o.String(key, "");
      for (const std::string& c : opt.choices)
        if (s == c) return s;
      o.Fail(key, "expected " + JoinChoices(opt.choices) + ", got \"" + s + "\"");
    }
    case OptionKind::kRange: Range2(o, key, opt.min, opt.max); return o.Raw(key);
  }
  return nullptr;
}

// What the options mean together, after each was read.
void CheckTogether(const JsonObject& o, const PlannerConfig& c) {
  if (c.candidates > 0 && c.budget_ms > 0.0)
    o.Fail("budget_ms", "give either planner.candidates (deterministic mode) or planner.budget_ms, not both");
  if (c.radius_plan < c.radius_true) o.Fail("radius_plan", "must be >= planner.radius_true");
  if (!(c.limits.f_max > c.limits.f_min)) o.Fail("f_max", "must be > planner.f_min");
  if (!(c.yaw_rate_max <= c.limits.w_max))
    o.Fail("yaw_rate_max", "must be in (0, " + NumberText(c.limits.w_max) + "] (planner.w_max), got " + NumberText(c.yaw_rate_max));
  // N = ceil(T / sample_dt) samples per candidate (SPEC §6) is bounded through T_max.
  if (limits::SampleCount(c.sampling.T_max, c.perception.sample_dt) > limits::kMaxSamplesPerCandidate)
    o.Fail("sample_dt", "gives ceil(T_max / sample_dt) = " + NumberText(std::ceil(c.sampling.T_max / c.perception.sample_dt)) +
                            " samples per candidate, more than the limit of " +
                            std::to_string(limits::kMaxSamplesPerCandidate) + " (T_max " + NumberText(c.sampling.T_max) +
                            " s): sample_dt must be >= " + NumberText(c.sampling.T_max / limits::kMaxSamplesPerCandidate));
}

}  // namespace

const std::vector<PlannerOption>& PlannerOptions() {
  static const std::vector<PlannerOption> table = MakeOptions();
  return table;
}

const PlannerOption* FindPlannerOption(const std::string& name) {
  for (const PlannerOption& o : PlannerOptions())
    if (o.name == name) return &o;
  return nullptr;
}

// The flight profile: SPEC §10 plus these. Each was measured in closed loop with `paplan sim`
// (docs/results/flight_profile.md: the defaults flown, and the yaw rule and depth policy chosen).
const std::vector<FlightSetting>& FlightSettings() {
  static const std::vector<FlightSetting> table = {
      {"tilt_max_deg", 25.0,
       "SPEC §4's thrust limits let the vehicle tilt 71°, and a forward camera pitched that far loses the features "
       "the VIO tracks: without a limit the agnostic planner lost its VIO in 23 of 30 road and 28 of 30 forest "
       "runs, with 25° in none of 20 (docs/scheduler.md, \"The tilt limit\")."},
      {"sampling_attitude", "level",
       "A camera pitched by acceleration pulls SPEC §2's body-frame end points down: every aware forest run dived "
       "to the minimum height, where the vertical window closes (docs/scheduler.md, \"Sampling that does not "
       "dive\")."},
      {"altitude_band", 0.6,
       "With level sampling, end points within 0.6 m of the goal's height keep the flight there: forest goals 11 "
       "→ 16 of 20 (docs/scheduler.md, \"Sampling that does not dive\")."},
      {"rest_clearance", 0.4,
       "A vehicle stopped within 0.5 m of a trunk has nothing left that the frame memory can clear round it: "
       "room to rest took the forest from 16 to 19 goals of 20 and indoors from 17 to 20 (docs/scheduler.md, "
       "\"Room to rest\")."},
      {"rescue_candidates", 64,
       "Embree's second opinion on the pyramids' conservative rejections raised the aware planner's forest speed "
       "under the tilt limit from 2.15 to 2.62 m/s (docs/scheduler.md, \"Embree second opinion\")."},
      {"yaw_mode", "aware",
       "The yaw as a decision variable: over 10 world seeds never used to tune it (4–13), the aware rule took "
       "the dense forest to more goals than facing the goal, and flew the road and the room faster, at the same "
       "safety; confirmed on world seeds 1–3 and 14–16 (docs/results/flight_profile.md). With k_perc 0 the "
       "end yaw faces the goal, so the agnostic baseline is the goal rule's."},
      {"k_perc", 30.0,
       "The perception weight that flies best under the flight profile: chosen on world seeds 4–13 of the dense "
       "forest (37 of 40 goals at 2.37 m/s against k_perc 100's 35 of 40 at 1.72 m/s) and confirmed on seeds "
       "1–3 and 14–18, where every world flies faster and the dense forest arrives more often "
       "(docs/results/flight_profile.md). On the trade-off curve k_perc 30 keeps most of k_perc 100's lower position "
       "std (road −16 % against −18 %, forest −25 % against −29 %) for a speed penalty of 1–6 % against 8–16 % "
       "(docs/results/tradeoff.md)."},
      {"invalid_depth", "max_range",
       "A hole in a depth image is mostly sky, range or a surface too oblique to return: as a wall at 0.5 m "
       "(occupied) it blocks every outdoor flight at once. As a surface at max_range_m the pyramids stay "
       "conservative and the frame memory and safety net still check the near field "
       "(docs/results/flight_profile.md measures both on a sensor with holes)."},
  };
  return table;
}

const char* ToString(Profile p) { return p == Profile::kFlight ? "flight" : "paper"; }

bool ParseProfile(const std::string& s, Profile* out) {
  if (s == "flight") *out = Profile::kFlight;
  else if (s == "paper") *out = Profile::kPaper;
  else return false;
  return true;
}

PlannerConfig::PlannerConfig() : PlannerConfig(Profile::kFlight) {}

PlannerConfig::PlannerConfig(Profile p) {
  profile = p;
  if (p != Profile::kFlight) return;
  // The paper's values with the flight table applied, worked out once: every FrameInput and
  // every default PlannerConfig starts from it.
  static const PlannerConfig flight = [] {
    PlannerConfig c(Profile::kPaper);
    for (const FlightSetting& s : FlightSettings()) FindPlannerOption(s.option)->set(c, s.value);
    c.profile = Profile::kFlight;
    return c;
  }();
  *this = flight;
}

PlannerConfig ProfileConfig(Profile profile) { return PlannerConfig(profile); }

json PlannerConfigJson(const PlannerConfig& config) {
  json j = json::object();
  j["profile"] = ToString(config.profile);
  for (const PlannerOption& o : PlannerOptions()) j[o.name] = o.get(config);
  return j;
}

Expected<PlannerConfig> ParsePlannerConfig(const json& j, const std::string& path) {
  return CatchFieldErrors<PlannerConfig>([&] {
    const JsonObject o(j, path);
    for (auto it = j.begin(); it != j.end(); ++it)
      if (it.key() != "profile" && FindPlannerOption(it.key()) == nullptr)
        throw FieldError(o.Field(it.key().c_str()) + ": unknown field");
    Profile profile = Profile::kFlight;
    if (o.Has("profile")) {
      const std::string name = o.String("profile", "flight");
      if (!ParseProfile(name, &profile)) o.Fail("profile", "expected flight or paper, got \"" + name + "\"");
    }
    PlannerConfig c(profile);
    for (const PlannerOption& opt : PlannerOptions())
      if (o.Has(opt.name.c_str())) opt.set(c, ReadOption(o, opt));
    CheckTogether(o, c);
    return c;
  });
}

}  // namespace paplan::core
