// The world catalogue of the simulator (docs/simulator.md, "Worlds"): the three scenes of the
// paper's experiments (indoor, road, forest), a harder dense forest (forest_dense, and
// forest_dense_thick with trunks twice as thick) and small worlds for tests (plane, box,
// blank_wall). One table in worlds.cc holds each world's name, builder and description;
// WorldNames, WorldCatalogue and MakeWorld read it.
// Every world is built (landmarks sampled, Embree scene committed) from the seed. The
// geometry of the random forests depends on the seed as well, so keep it fixed across runs
// that are compared.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sim/world.h"

namespace paplan::sim {

// The names, in catalogue order.
std::vector<std::string> WorldNames();

struct WorldInfo {
  std::string name;
  std::string description;  // one line: the scene, the mission and the light level
  bool for_tests = false;   // a small world for the tests, not a scene to fly experiments in
};
// The names with their descriptions, in catalogue order.
std::vector<WorldInfo> WorldCatalogue();

// The named world, built. An unknown name is InvalidArgument naming the field "world".
Expected<World> MakeWorld(const std::string& name, std::uint64_t seed = 1);

}  // namespace paplan::sim
