// Tests of core/cost_scenario.cc: the `paplan cost` scenario's fields, its bounds, and that the
// streamed file reader gives what parsing the document gives.
#include "paplan/core/cost_scenario.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "paplan/core/json_text.h"

namespace paplan::core {
namespace {

nlohmann::json Parse(const std::string& text) {
  auto j = ParseJsonText(text, "test");
  EXPECT_TRUE(j.ok()) << j.status().message();
  return j.ok() ? *j : nlohmann::json();
}

// Expects an error whose message starts with the given field name.
void ExpectFieldError(const Status& s, const std::string& field) {
  ASSERT_FALSE(s.ok()) << "expected an error about " << field;
  EXPECT_EQ(s.message().rfind(field, 0), 0u) << s.message();
  EXPECT_EQ(s.message().find('\n'), std::string::npos) << "one line: " << s.message();
}

const char* kScenario = R"({"camera": {"fx": 96, "fy": 96, "cx": 80, "cy": 60, "width": 160, "height": 120},
    "perception": {"sample_dt": 0.05}, "goal": [10, 0, 1], "features": [[5, 0, 1], [6, 1, 2]],
    "yaw_hold_radius": 0.5,
    "candidates": [{"p0": [0, 0, 1], "pf": [1, 0, 1], "T": 2},
                   {"p0": [0, 0, 1], "v0": [1, 0, 0], "a0": [0, 0, 1], "pf": [2, 1, 1], "T": 1.5, "yaw0": 0.25}]})";

TEST(CostScenario, CandidateDurationAndSampleCountAreBounded) {
  const std::string head = R"({"camera": {"fx": 96, "fy": 96, "cx": 80, "cy": 60, "width": 160, "height": 120},
      "goal": [10, 0, 1], "features": [[5, 0, 1]], )";
  ExpectFieldError(ParseCostScenario(Parse(head + R"("candidates": [{"p0": [0,0,1], "pf": [1,0,1], "T": 1e8}]})")).status(),
                   "candidates[0].T");
  ExpectFieldError(ParseCostScenario(Parse(head + R"("perception": {"sample_dt": 1e-9},
      "candidates": [{"p0": [0,0,1], "pf": [1,0,1], "T": 1}]})")).status(),
                   "candidates[0].T");
  ExpectFieldError(ParseCostScenario(Parse(head + R"("candidates": [{"p0": [0,0,1], "v0": [1e300,0,0], "pf": [1,0,1], "T": 1}]})")).status(),
                   "candidates[0].v0[0]");
  const auto ok = ParseCostScenario(Parse(head + R"("perception": {"sample_dt": 0.01},
      "candidates": [{"p0": [0,0,1], "pf": [1,0,1], "T": 2}]})"));
  EXPECT_TRUE(ok.ok()) << ok.status().message();
}

TEST(CostScenario, ReadsEveryFieldAndDefaultsTheOptionalOnes) {
  const auto s = ParseCostScenario(Parse(kScenario));
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s->camera.width, 160);
  EXPECT_EQ(s->perception.sample_dt, 0.05);
  EXPECT_EQ(s->goal, Vec3(10, 0, 1));
  ASSERT_EQ(s->features.size(), 2u);
  EXPECT_EQ(s->features[1], Vec3(6, 1, 2));
  EXPECT_EQ(s->yaw_hold_radius, 0.5);
  ASSERT_EQ(s->candidates.size(), 2u);
  EXPECT_EQ(s->candidates[0].v0, Vec3::Zero());
  EXPECT_FALSE(s->candidates[0].has_yaw0);
  EXPECT_EQ(s->candidates[1].a0, Vec3(0, 0, 1));
  EXPECT_TRUE(s->candidates[1].has_yaw0);
  EXPECT_EQ(s->candidates[1].yaw0, 0.25);
  ExpectFieldError(ParseCostScenario(Parse(R"({"camera": {"fx": 96, "fy": 96, "cx": 80, "cy": 60, "width": 160,
      "height": 120}, "goal": [10, 0, 1], "features": [], "candidates": [], "extra": 1})")).status(), "extra");
  ExpectFieldError(ParseCostScenario(Parse(R"({"camera": {"fx": "a"}, "goal": [10, 0, 1], "features": [],
      "candidates": []})")).status(), "camera.fx");
  ExpectFieldError(ParseCostScenario(Parse(R"({"camera": {"fx": 96, "fy": 96, "cx": 80, "cy": 60, "width": 160,
      "height": 120}, "goal": [10, 0, 1], "features": [[1, 2]], "candidates": []})")).status(), "features[0]");
}

TEST(CostScenario, LoadingTheFileGivesWhatParsingTheDocumentGives) {
  const std::string path = (std::filesystem::temp_directory_path() / "paplan_cost_scenario_test.json").string();
  std::ofstream(path) << kScenario;
  const auto loaded = LoadCostScenario(path);
  const auto parsed = ParseCostScenario(Parse(kScenario));
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  ASSERT_TRUE(parsed.ok());
  ASSERT_EQ(loaded->candidates.size(), parsed->candidates.size());
  for (std::size_t i = 0; i < parsed->candidates.size(); ++i) {
    EXPECT_EQ(loaded->candidates[i].p0, parsed->candidates[i].p0);
    EXPECT_EQ(loaded->candidates[i].v0, parsed->candidates[i].v0);
    EXPECT_EQ(loaded->candidates[i].a0, parsed->candidates[i].a0);
    EXPECT_EQ(loaded->candidates[i].pf, parsed->candidates[i].pf);
    EXPECT_EQ(loaded->candidates[i].T, parsed->candidates[i].T);
    EXPECT_EQ(loaded->candidates[i].has_yaw0, parsed->candidates[i].has_yaw0);
    EXPECT_EQ(loaded->candidates[i].yaw0, parsed->candidates[i].yaw0);
  }
  EXPECT_EQ(loaded->features, parsed->features);
  EXPECT_EQ(loaded->goal, parsed->goal);
  // The same errors, naming the same field.
  std::ofstream(path) << R"({"camera": {"fx": 96, "fy": 96, "cx": 80, "cy": 60, "width": 160, "height": 120},
      "goal": [10, 0, 1], "features": [], "candidates": [{"p0": [0, 0, 1], "pf": [1, 0, 1], "T": -1}]})";
  const auto bad = LoadCostScenario(path);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().message().rfind("candidates[0].T", 0), 0u) << bad.status().message();
  std::remove(path.c_str());
}

}  // namespace
}  // namespace paplan::core
