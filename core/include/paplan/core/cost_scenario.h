// The `paplan cost` scenario (SPEC §9, docs/input_formats.md): a camera, perception settings,
// features and the candidates whose perception and speed costs are asked for, and its JSON form.
// Errors name the field, as config.h's; sizes are bounded (limits.h).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "paplan/core/config.h"

namespace paplan::core {

// A candidate as the `cost` command takes it: min-jerk from (p0, v0, a0) to rest at pf.
struct CandidateSpec {
  Vec3 p0 = Vec3::Zero(), v0 = Vec3::Zero(), a0 = Vec3::Zero(), pf = Vec3::Zero();
  double T = 1.0;
  bool has_yaw0 = false;  // yaw to hold if the start is inside the hold radius
  double yaw0 = 0.0;
};

struct CostScenario {
  Camera camera;
  PerceptionConfig perception;
  Vec3 goal = Vec3::Zero();
  std::vector<Vec3> features;  // world frame
  std::vector<CandidateSpec> candidates;
  double yaw_hold_radius = kDefaultYawHoldRadius;
};

Expected<CostScenario> ParseCostScenario(const nlohmann::json& j);
// Reads SCENARIO.json with its candidates parsed one by one as the file is parsed (memory does
// not hold the candidates' JSON); the same checks and errors as ParseCostScenario.
Expected<CostScenario> LoadCostScenario(const std::string& path);

}  // namespace paplan::core
