// End-to-end tests of the `paplan` binary: the SPEC §9 output contract and the exit-2 rule for
// bad input (one stderr line naming the field, nothing on stdout).
#include <gtest/gtest.h>

#include <cstdio>

#include <nlohmann/json.hpp>
#include <string>

#include "testing/run_command.h"

namespace paplan {
namespace {

using nlohmann::json;

json GoodScenario() {
  json features = json::array();
  for (int i = 0; i < 60; ++i) features.push_back({6.0, -2.0 + 0.4 * (i % 10), 0.2 + 0.3 * (i / 10)});
  return json{{"camera", {{"fx", 386}, {"fy", 386}, {"cx", 320}, {"cy", 240}, {"width", 640}, {"height", 480},
                          {"exposure_s", 0.008}, {"sigma_px", 3.0}}},
              {"perception", {{"sample_dt", 1.0 / 15.0}, {"min_visible_features", 6}}},
              {"goal", {10, 0, 1}},
              {"features", features},
              {"candidates", json::array({json{{"p0", {0, 0, 1}}, {"v0", {0.5, 0, 0}}, {"a0", {0, 0, 0}},
                                               {"pf", {3, 0.5, 1}}, {"T", 2.0}},
                                          json{{"p0", {0, 0, 1}}, {"pf", {2, 0, 1}}, {"T", 1.0}}})}};
}

class PaplanCli : public ::testing::Test {
 protected:
  testing::CommandResult Run(const std::string& args) {
    return testing::RunCommand(std::string(PAPLAN_BINARY) + " " + args, dir_.path());
  }
  testing::CommandResult Cost(const std::string& text, const std::string& extra = "") {
    const auto path = dir_.path() / "scenario.json";
    testing::WriteFile(path, text);
    return Run("cost '" + path.string() + "' " + extra);
  }
  // Bad input: exit 2, one line on stderr naming the field, nothing on stdout.
  void ExpectBadInput(const testing::CommandResult& r, const std::string& field) {
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
    ASSERT_FALSE(r.err.empty());
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "expected one line: " << r.err;
    EXPECT_NE(r.err.find(field), std::string::npos) << "expected " << field << " in: " << r.err;
  }
  testing::TempDir dir_;
};

TEST_F(PaplanCli, CostPrintsTheSpecOutputForEachCandidate) {
  const auto r = Cost(GoodScenario().dump());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json out = json::parse(r.out);
  ASSERT_EQ(out["candidates"].size(), 2u);
  const json& c0 = out["candidates"][0];
  EXPECT_TRUE(c0["c_perc"].is_number());
  EXPECT_GT(c0["c_perc"].get<double>(), 0.0);
  EXPECT_LT(c0["c_speed"].get<double>(), 0.0);  // moving towards the goal
  ASSERT_EQ(c0["samples"].size(), 30u);       // T = 2 s at 1/15 s
  EXPECT_NEAR(c0["samples"][29]["t"].get<double>(), 2.0, 1e-12);
  EXPECT_EQ(c0["samples"][0]["pos_std"].size(), 3u);
  EXPECT_GE(c0["samples"][0]["visible"].get<int>(), 6);
  // c_perc is the mean of the per-sample std sums over 3N.
  double sum = 0.0;
  for (const auto& s : c0["samples"]) sum += s["pos_std"][0].get<double>() + s["pos_std"][1].get<double>() + s["pos_std"][2].get<double>();
  EXPECT_NEAR(c0["c_perc"].get<double>(), sum / 90.0, 1e-12);
}

TEST_F(PaplanCli, CostWritesNullForADegeneratePose) {
  json sc = GoodScenario();
  sc["features"] = json::array({{6, 0, 1}, {6, 1, 1}});  // two features: never enough
  const auto r = Cost(sc.dump(), "--backend scalar");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json out = json::parse(r.out);
  EXPECT_TRUE(out["candidates"][0]["c_perc"].is_null());
  EXPECT_TRUE(out["candidates"][0]["samples"][0]["pos_std"].is_null());
  EXPECT_EQ(out["candidates"][0]["samples"][0]["visible"], 2);
}

TEST_F(PaplanCli, CostRejectsAMissingField) {
  json sc = GoodScenario();
  sc.erase("goal");
  ExpectBadInput(Cost(sc.dump()), "goal");
  sc = GoodScenario();
  sc["camera"].erase("fx");
  ExpectBadInput(Cost(sc.dump()), "camera.fx");
  sc = GoodScenario();
  sc["candidates"][1].erase("pf");
  ExpectBadInput(Cost(sc.dump()), "candidates[1].pf");
}

TEST_F(PaplanCli, CostRejectsAWrongType) {
  json sc = GoodScenario();
  sc["camera"]["fy"] = "386";
  ExpectBadInput(Cost(sc.dump()), "camera.fy");
  sc = GoodScenario();
  sc["features"] = 5;
  ExpectBadInput(Cost(sc.dump()), "features");
}

TEST_F(PaplanCli, CostRejectsNaN) {
  std::string text = GoodScenario().dump();
  const std::string needle = "\"T\":1.0";
  const auto pos = text.find(needle);
  ASSERT_NE(pos, std::string::npos);
  text.replace(pos, needle.size(), "\"T\":NaN");
  ExpectBadInput(Cost(text), "candidates[1].T");
}

TEST_F(PaplanCli, CostRejectsNonPositiveDuration) {
  json sc = GoodScenario();
  sc["candidates"][0]["T"] = 0.0;
  ExpectBadInput(Cost(sc.dump()), "candidates[0].T");
  sc["candidates"][0]["T"] = -1.0;
  ExpectBadInput(Cost(sc.dump()), "candidates[0].T");
}

TEST_F(PaplanCli, CostRejectsAWrongArrayLength) {
  json sc = GoodScenario();
  sc["goal"] = {1, 2};
  ExpectBadInput(Cost(sc.dump()), "goal");
  sc = GoodScenario();
  sc["features"][7] = {1, 2, 3, 4};
  ExpectBadInput(Cost(sc.dump()), "features[7]");
}

TEST_F(PaplanCli, CostRejectsInvalidJson) {
  ExpectBadInput(Cost("{\"camera\": {"), "invalid JSON");
}

TEST_F(PaplanCli, CostRejectsAMissingFileAndAnUnknownBackend) {
  ExpectBadInput(Run("cost /nonexistent/scenario.json"), "/nonexistent/scenario.json");
  ExpectBadInput(Cost(GoodScenario().dump(), "--backend quantum"), "--backend");
}

TEST_F(PaplanCli, CostRejectsAnUnknownFieldSoTyposAreNotSilentlyIgnored) {
  json sc = GoodScenario();
  sc["camera"]["exposure_ms"] = 8;
  ExpectBadInput(Cost(sc.dump()), "camera.exposure_ms");
}

TEST_F(PaplanCli, DemoPlansTheBuiltInSceneAndDrawsTheOverlay) {
  const auto png = dir_.path() / "demo.png";
  const auto r = Run("demo --candidates 500 --png '" + png.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* row : {"aware    sunny", "agnostic sunny", "aware    dark"}) EXPECT_NE(r.out.find(row), std::string::npos) << row;
  EXPECT_EQ(r.out.find("no solution"), std::string::npos) << r.out;
  const std::string bytes = testing::ReadFile(png);
  ASSERT_GT(bytes.size(), 1000u);
  EXPECT_EQ(bytes.substr(1, 3), "PNG");
}

// The demo's frame, written as FRAME.json + a millimetre depth PNG, planned by `paplan plan`:
// the same choice as the demo's own aware row at indoor light (the JSON round trip and the
// millimetre depth change nothing the planner decides on).
TEST_F(PaplanCli, DemoWritesItsFrameAndPlanReproducesTheDemosChoice) {
  const auto frame_dir = dir_.path() / "frame";
  const auto demo = Run("demo --candidates 500 --png '' --write-frame '" + frame_dir.string() + "'");
  ASSERT_EQ(demo.exit_code, 0) << demo.err;
  const std::size_t row = demo.out.find("aware    indoor 8 ms");
  ASSERT_NE(row, std::string::npos) << demo.out;
  double x = 0, y = 0, T = 0;
  ASSERT_EQ(std::sscanf(demo.out.c_str() + row, "aware    indoor 8 ms | %lf %lf %lf", &x, &y, &T), 3);
  const auto plan = Run("plan '" + (frame_dir / "frame.json").string() + "'");
  ASSERT_EQ(plan.exit_code, 0) << plan.err;
  const json out = json::parse(plan.out);
  EXPECT_EQ(out["status"], "ok");
  EXPECT_EQ(out["counters"]["generated"], 500);
  EXPECT_NEAR(out["best"]["pf"][0].get<double>(), x, 0.005);
  EXPECT_NEAR(out["best"]["pf"][1].get<double>(), y, 0.005);
  EXPECT_NEAR(out["best"]["T"].get<double>(), T, 0.005);
  const auto verify = Run("verify '" + (frame_dir / "frame.json").string() + "' --candidates 200 --seed 1");
  ASSERT_EQ(verify.exit_code, 0) << verify.err;
  EXPECT_EQ(json::parse(verify.out)["false_accept"], 0);
}

TEST_F(PaplanCli, UnknownSubcommandIsBadInput) {
  const auto r = Run("fly");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(r.out.empty());
}

}  // namespace
}  // namespace paplan
