// `paplan cost --backend scalar|simd|cuda` (SPEC §9): every backend prints the same
// JSON shape, the float32 backends agree with the float64 one to the SPEC §6 tolerance, and a
// backend that is missing is bad input (exit 2, one stderr line naming --backend).
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "paplan/kernels/perception_engine.h"
#include "testing/run_command.h"

namespace paplan {
namespace {

using nlohmann::json;

// Random features ahead of three forward candidates, with a lever arm (seeded).
json Scenario() {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  json features = json::array();
  for (int i = 0; i < 200; ++i) features.push_back({1.0 + 11.0 * u(rng), -5.0 + 10.0 * u(rng), -1.0 + 4.0 * u(rng)});
  return json{{"camera", {{"fx", 386}, {"fy", 386}, {"cx", 320}, {"cy", 240}, {"width", 640}, {"height", 480},
                          {"exposure_s", 0.008}, {"sigma_px", 3.0}, {"t_BC", {0.1, 0.0, 0.05}}}},
              {"perception", {{"sample_dt", 1.0 / 15.0}, {"min_visible_features", 6}}},
              {"goal", {10, 0, 1}},
              {"features", features},
              {"candidates", json::array({json{{"p0", {0, 0, 1}}, {"v0", {1.5, 0, 0}}, {"pf", {3, 0.5, 1}}, {"T", 2.0}},
                                          json{{"p0", {0, 0, 1}}, {"pf", {2, -1, 1.2}}, {"T", 1.0}},
                                          json{{"p0", {0, 0, 1}}, {"v0", {0, 2, 0}}, {"pf", {4, 0, 1}}, {"T", 3.5}}})}};
}

class CostCommand : public ::testing::Test {
 protected:
  testing::CommandResult Cost(const std::string& extra) {
    const auto path = dir_.path() / "scenario.json";
    testing::WriteFile(path, Scenario().dump());
    return testing::RunCommand(std::string(PAPLAN_BINARY) + " cost '" + path.string() + "' " + extra, dir_.path());
  }
  testing::TempDir dir_;
};

// Same keys, sample times, visible counts and c_speed; c_perc and pos_std within tol.
void ExpectSameCosts(const json& a, const json& b, double tol) {
  ASSERT_EQ(a["candidates"].size(), b["candidates"].size());
  for (std::size_t i = 0; i < a["candidates"].size(); ++i) {
    const json& ca = a["candidates"][i];
    const json& cb = b["candidates"][i];
    EXPECT_EQ(ca.size(), 3u);
    EXPECT_EQ(ca["c_speed"], cb["c_speed"]);
    ASSERT_EQ(ca["c_perc"].is_null(), cb["c_perc"].is_null());
    if (!ca["c_perc"].is_null()) {
      EXPECT_NEAR(ca["c_perc"].get<double>(), cb["c_perc"].get<double>(), tol * ca["c_perc"].get<double>());
    }
    ASSERT_EQ(ca["samples"].size(), cb["samples"].size());
    for (std::size_t j = 0; j < ca["samples"].size(); ++j) {
      const json& sa = ca["samples"][j];
      const json& sb = cb["samples"][j];
      EXPECT_EQ(sa.size(), 3u);
      EXPECT_EQ(sa["t"], sb["t"]);
      EXPECT_EQ(sa["visible"], sb["visible"]);
      ASSERT_EQ(sa["pos_std"].is_null(), sb["pos_std"].is_null());
      for (std::size_t k = 0; k < 3 && !sa["pos_std"].is_null(); ++k)
        EXPECT_NEAR(sa["pos_std"][k].get<double>(), sb["pos_std"][k].get<double>(),
                    1e-3 * sa["pos_std"][k].get<double>());
    }
  }
}

TEST_F(CostCommand, SimdAndTheDefaultBackendAgreeWithTheScalarReference) {
  const auto scalar = Cost("--backend scalar");
  ASSERT_EQ(scalar.exit_code, 0) << scalar.err;
  const json ref = json::parse(scalar.out);
  ASSERT_FALSE(ref["candidates"][0]["c_perc"].is_null()) << "the scenario should see enough features";
  for (const std::string extra : {"--backend simd", ""}) {
    SCOPED_TRACE(extra.empty() ? "default backend" : extra);
    const auto r = Cost(extra);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    ExpectSameCosts(ref, json::parse(r.out), 1e-4);
  }
}

TEST_F(CostCommand, CudaRunsWhenAvailableAndIsBadInputOtherwise) {
  const auto r = Cost("--backend cuda");
  const core::Status s = kernels::CheckBackend(kernels::Backend::kCuda);
  if (s.ok()) {
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto scalar = Cost("--backend scalar");
    ExpectSameCosts(json::parse(scalar.out), json::parse(r.out), 1e-4);
    return;
  }
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(r.out.empty()) << r.out;
  ASSERT_FALSE(r.err.empty());
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "expected one line: " << r.err;
  EXPECT_NE(r.err.find("--backend"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(s.message()), std::string::npos) << r.err;  // says why
}

TEST_F(CostCommand, AnUnknownBackendNamesTheOption) {
  const auto r = Cost("--backend avx");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(r.out.empty());
  EXPECT_NE(r.err.find("--backend"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("avx"), std::string::npos) << r.err;
}

// The output is written candidate by candidate (chunks of 1024); it is still the one document
// that a single dump would write, and the candidates keep their order and costs.
TEST_F(CostCommand, StreamedOutputIsTheDocumentOfASingleDump) {
  json s = Scenario();
  json cands = json::array();
  for (int i = 0; i < 1030; ++i)
    cands.push_back(json{{"p0", {0, 0, 1}}, {"v0", {0.5, 0, 0}}, {"pf", {2.0 + 0.001 * i, -0.5 + 0.0004 * i, 1}},
                         {"T", 0.5 + 0.001 * i}});
  s["candidates"] = cands;
  const auto path = dir_.path() / "many.json";
  testing::WriteFile(path, s.dump());
  const auto r =
      testing::RunCommand(std::string(PAPLAN_BINARY) + " cost '" + path.string() + "' --backend scalar", dir_.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json out = json::parse(r.out);
  EXPECT_EQ(r.out, out.dump(2) + "\n");
  ASSERT_EQ(out["candidates"].size(), 1030u);
  // Each candidate as when it is evaluated alone.
  for (int i : {0, 1023, 1024, 1029}) {
    json one = s;
    one["candidates"] = json::array({cands[static_cast<std::size_t>(i)]});
    testing::WriteFile(path, one.dump());
    const auto single =
        testing::RunCommand(std::string(PAPLAN_BINARY) + " cost '" + path.string() + "' --backend scalar", dir_.path());
    ASSERT_EQ(single.exit_code, 0) << single.err;
    EXPECT_EQ(json::parse(single.out)["candidates"][0], out["candidates"][static_cast<std::size_t>(i)]) << i;
  }
  // No candidates: an empty array.
  s["candidates"] = json::array();
  testing::WriteFile(path, s.dump());
  const auto none = testing::RunCommand(std::string(PAPLAN_BINARY) + " cost '" + path.string() + "'", dir_.path());
  ASSERT_EQ(none.exit_code, 0) << none.err;
  EXPECT_EQ(none.out, "{\n  \"candidates\": []\n}\n");
}

}  // namespace
}  // namespace paplan
