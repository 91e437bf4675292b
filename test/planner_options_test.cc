// The option table and the profiles (core/planner_options.h): every option is read, written back
// and checked through one declaration; the flight profile is PlannerConfig{}; the paper profile
// is SPEC §10's table.
#include "paplan/core/planner_options.h"

#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>

namespace paplan::core {
namespace {

using nlohmann::json;

Expected<PlannerConfig> Parse(const char* text) { return ParsePlannerConfig(json::parse(text)); }

TEST(PlannerOptions, NamesAreUniqueAndEachHasASourceAUnitColumnAndHelp) {
  std::set<std::string> names;
  for (const PlannerOption& o : PlannerOptions()) {
    EXPECT_TRUE(names.insert(o.name).second) << o.name;
    EXPECT_FALSE(o.help.empty()) << o.name;
    EXPECT_TRUE(o.source.rfind("SPEC §", 0) == 0 || o.source == "extension") << o.name << ": " << o.source;
    EXPECT_EQ(FindPlannerOption(o.name), &o);
    if (o.kind == OptionKind::kChoice) {
      EXPECT_GE(o.choices.size(), 2u) << o.name;
    }
  }
  EXPECT_EQ(FindPlannerOption("profile"), nullptr);  // it selects the values; it is not one
  EXPECT_EQ(FindPlannerOption("no_such_option"), nullptr);
}

// The names FRAME.json's `planner` took before the table: all still read.
TEST(PlannerOptions, EveryEarlierNameIsAnOption) {
  for (const char* name :
       {"k_perc", "seed", "threads", "candidates", "budget_ms", "prune", "safety_net", "radius_true", "radius_plan",
        "min_check_depth", "invalid_depth", "invalid_depth_m", "max_range_m", "f_min", "f_max", "w_max", "v_max",
        "tilt_max_deg", "z_floor", "depth_range", "T_range", "sample_dt", "min_visible_features", "yaw_hold_radius",
        "yaw_mode", "goal_tolerance", "edge_margin_px", "goal_candidates", "rescue_candidates", "blind_zone",
        "memory_frames", "memory_keyframe_m", "memory_drift_per_m", "memory_keep_cleared", "launch_clearance",
        "way_out", "sampling_attitude", "altitude_band", "rest_clearance", "rest_cost", "yaw_spread", "yaw_rate_max"})
    EXPECT_NE(FindPlannerOption(name), nullptr) << name;
}

TEST(PlannerOptions, TheDefaultConfigurationIsTheFlightProfile) {
  const PlannerConfig library;
  EXPECT_EQ(library.profile, Profile::kFlight);
  EXPECT_EQ(PlannerConfigJson(library), PlannerConfigJson(ProfileConfig(Profile::kFlight)));
  auto empty = ParsePlannerConfig(json::object());
  ASSERT_TRUE(empty.ok());
  EXPECT_EQ(PlannerConfigJson(*empty), PlannerConfigJson(library));
  auto named = Parse(R"({"profile": "flight"})");
  ASSERT_TRUE(named.ok());
  EXPECT_EQ(PlannerConfigJson(*named), PlannerConfigJson(library));
}

// The flight table changes only what it names, each to another value than the paper's, and
// says why.
TEST(PlannerOptions, TheFlightProfileIsThePapersWithItsTableApplied) {
  const json paper = PlannerConfigJson(PlannerConfig(Profile::kPaper));
  const json flight = PlannerConfigJson(PlannerConfig(Profile::kFlight));
  std::set<std::string> named;
  for (const FlightSetting& s : FlightSettings()) {
    ASSERT_NE(FindPlannerOption(s.option), nullptr) << s.option;
    EXPECT_TRUE(named.insert(s.option).second) << s.option;
    EXPECT_EQ(flight[s.option], s.value) << s.option;
    EXPECT_NE(paper[s.option], s.value) << s.option << ": the same as the paper's";
    EXPECT_GT(s.why.size(), 40u) << s.option;
  }
  for (const PlannerOption& o : PlannerOptions()) {
    if (!named.count(o.name)) {
      EXPECT_EQ(flight[o.name], paper[o.name]) << o.name;
    }
  }
  EXPECT_EQ(flight["profile"], "flight");
  EXPECT_EQ(paper["profile"], "paper");
}

// SPEC §10's table, value by value.
TEST(PlannerOptions, ThePaperProfileIsSpec10) {
  const PlannerConfig p(Profile::kPaper);
  EXPECT_EQ(p.k_perc, 100.0);
  EXPECT_EQ(p.radius_true, 0.26);
  EXPECT_EQ(p.radius_plan, 0.46);
  EXPECT_EQ(p.min_check_depth, 1.0);
  EXPECT_EQ(p.depth.invalid, InvalidDepthPolicy::kOccupied);
  EXPECT_EQ(p.depth.invalid_depth_m, 0.5);
  EXPECT_EQ(p.depth.max_range_m, 20.0);
  EXPECT_EQ(p.limits.f_min, 5.0);
  EXPECT_EQ(p.limits.f_max, 30.0);
  EXPECT_EQ(p.limits.w_max, 20.0);
  EXPECT_EQ(p.v_max, 5.0);
  EXPECT_EQ(p.sampling.depth_min, 1.5);
  EXPECT_EQ(p.sampling.depth_max, 4.0);
  EXPECT_EQ(p.sampling.T_min, 1.0);
  EXPECT_EQ(p.sampling.T_max, 4.0);
  EXPECT_EQ(p.goal_tolerance, 0.3);
  EXPECT_EQ(p.perception.sample_dt, 1.0 / 15.0);
  // No extension that changes the search: no tilt limit, body-frame sampling, no band, no
  // second opinion, no room-to-rest cost, no floor.
  EXPECT_EQ(p.tilt_max_deg, 90.0);
  EXPECT_EQ(p.sampling.attitude, SamplingAttitude::kBody);
  EXPECT_EQ(p.sampling.altitude_band, 0.0);
  EXPECT_EQ(p.rescue_candidates, 0);
  EXPECT_EQ(p.rest_clearance, 0.0);
  EXPECT_FALSE(p.has_floor);
  EXPECT_EQ(p.yaw_mode, YawMode::kFaceGoal);
}

TEST(PlannerOptions, AnExplicitOptionOverridesTheProfile) {
  auto c = Parse(R"({"profile": "paper", "tilt_max_deg": 30, "rescue_candidates": 8})");
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->profile, Profile::kPaper);
  EXPECT_EQ(c->tilt_max_deg, 30.0);
  EXPECT_EQ(c->rescue_candidates, 8);
  EXPECT_EQ(c->sampling.attitude, SamplingAttitude::kBody);  // the rest is the paper's
  auto f = Parse(R"({"rescue_candidates": 0, "altitude_band": 0})");
  ASSERT_TRUE(f.ok()) << f.status().message();
  EXPECT_EQ(f->rescue_candidates, 0);
  EXPECT_EQ(f->sampling.altitude_band, 0.0);
  EXPECT_EQ(f->tilt_max_deg, 25.0);  // the rest is the flight profile's
}

// What PlannerConfigJson writes, ParsePlannerConfig reads back to the same configuration, for
// both profiles and for a configuration with every nullable option set.
TEST(PlannerOptions, TheJsonFormRoundTrips) {
  for (Profile p : {Profile::kFlight, Profile::kPaper}) {
    const json j = PlannerConfigJson(PlannerConfig(p));
    auto back = ParsePlannerConfig(j);
    ASSERT_TRUE(back.ok()) << back.status().message();
    EXPECT_EQ(PlannerConfigJson(*back), j);
  }
  auto set = Parse(R"({"candidates": 500, "z_floor": 0.6, "seed": 18446744073709551615, "yaw_mode": "aware",
                       "depth_range": [2, 5], "invalid_depth": "occupied"})");
  ASSERT_TRUE(set.ok()) << set.status().message();
  const json j = PlannerConfigJson(*set);
  EXPECT_EQ(j["candidates"], 500);
  EXPECT_EQ(j["z_floor"], 0.6);
  EXPECT_EQ(j["budget_ms"], nullptr);
  auto back = ParsePlannerConfig(j);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(PlannerConfigJson(*back), j);
  EXPECT_TRUE(back->has_floor);
  EXPECT_EQ(back->seed, 18446744073709551615ull);
  // null is "not set".
  auto unset = Parse(R"({"z_floor": null, "candidates": null, "budget_ms": null})");
  ASSERT_TRUE(unset.ok()) << unset.status().message();
  EXPECT_FALSE(unset->has_floor);
  EXPECT_EQ(unset->candidates, 0);
}

// One line naming the field, for a bad profile, range, type and combination.
TEST(PlannerOptions, BadValuesNameTheOption) {
  struct Case {
    const char* json;
    const char* field;
  };
  for (const Case& c : {Case{R"({"profile": "race"})", "planner.profile: expected flight or paper"},
                        Case{R"({"profile": 3})", "planner.profile"},
                        Case{R"({"tilt_max_deg": 120})", "planner.tilt_max_deg: must be in (0, 90]"},
                        Case{R"({"rescue_candidates": 2000})", "planner.rescue_candidates"},
                        Case{R"({"yaw_mode": "spin"})", "planner.yaw_mode: expected goal, velocity or aware"},
                        Case{R"({"way_out": "yes"})", "planner.way_out"},
                        Case{R"({"z_floor": "low"})", "planner.z_floor"},
                        Case{R"({"candidates": 10, "budget_ms": 50})", "planner.budget_ms"},
                        Case{R"({"w_max": 1})", "planner.yaw_rate_max"},
                        Case{R"({"depth_range": [4, 2]})", "planner.depth_range"},
                        Case{R"({"colour": "red"})", "planner.colour: unknown field"}}) {
    const Status s = Parse(c.json).status();
    ASSERT_FALSE(s.ok()) << c.json;
    EXPECT_EQ(s.message().rfind(c.field, 0), 0u) << c.json << " -> " << s.message();
    EXPECT_EQ(s.message().find('\n'), std::string::npos) << s.message();
  }
}

TEST(PlannerOptions, FlagsReadTheirTextAsTheOptionsJson) {
  EXPECT_EQ(SimFlagName("tilt_max_deg"), "--tilt-max-deg");
  EXPECT_EQ(SimFlagName("T_range"), "--T-range");
  auto num = OptionValueFromText(*FindPlannerOption("tilt_max_deg"), "25");
  ASSERT_TRUE(num.ok());
  EXPECT_EQ(*num, json(25.0));
  EXPECT_FALSE(OptionValueFromText(*FindPlannerOption("tilt_max_deg"), "25deg").ok());
  EXPECT_EQ(*OptionValueFromText(*FindPlannerOption("rescue_candidates"), "64"), json(64));
  EXPECT_FALSE(OptionValueFromText(*FindPlannerOption("rescue_candidates"), "6.4").ok());
  EXPECT_EQ(*OptionValueFromText(*FindPlannerOption("way_out"), "false"), json(false));
  EXPECT_FALSE(OptionValueFromText(*FindPlannerOption("way_out"), "maybe").ok());
  EXPECT_EQ(*OptionValueFromText(*FindPlannerOption("depth_range"), "1.5,4"), json::array({1.5, 4.0}));
  EXPECT_FALSE(OptionValueFromText(*FindPlannerOption("depth_range"), "1.5").ok());
  EXPECT_EQ(*OptionValueFromText(*FindPlannerOption("z_floor"), "none"), json(nullptr));
  EXPECT_EQ(*OptionValueFromText(*FindPlannerOption("seed"), "18446744073709551615"),
            json(std::uint64_t{18446744073709551615ull}));
  EXPECT_FALSE(OptionValueFromText(*FindPlannerOption("seed"), "-1").ok());
  EXPECT_FALSE(OptionValueFromText(*FindPlannerOption("v_max"), "none").ok());
  // A flag's value is then checked by the same reader as a file's.
  json j = {{"tilt_max_deg", *OptionValueFromText(*FindPlannerOption("tilt_max_deg"), "95")}};
  EXPECT_FALSE(ParsePlannerConfig(j).ok());
}

// docs/configuration.md is the table's: regenerate it with `paplan config --markdown`.
TEST(ConfigurationDoc, TheFileIsTheTables) {
  std::ifstream f(PAPLAN_SOURCE_DIR "/docs/configuration.md");
  ASSERT_TRUE(f) << "docs/configuration.md is missing";
  std::stringstream text;
  text << f.rdbuf();
  EXPECT_EQ(text.str(), ConfigurationMarkdown())
      << "docs/configuration.md differs from the option table: build/tools/paplan config --markdown > "
         "docs/configuration.md";
  for (const PlannerOption& o : PlannerOptions())
    EXPECT_NE(text.str().find("| `" + o.name + "` |"), std::string::npos) << o.name;
}

}  // namespace
}  // namespace paplan::core
