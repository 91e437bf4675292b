// The world catalogue of the simulator (issue 5, "Worlds"): the three scenes of the paper's
// experiments and small worlds for tests.
//
//   indoor      8 × 5 × 3 m room; fly 4 m to a goal at 1.2 m height around a tall box and two
//               pillars. Textured walls (denser on the left), a sparser floor. 8 ms exposure.
//   road        fly 20 m forward at 2 m height along a road; a forest of trunks on the left
//               (dense features), grass on the right; the road itself is almost blank.
//               0.05 ms exposure (sunny).
//   forest      fly 30 m at 1.5 m height through tree trunks; the forest floor has more
//               features than the trunks (as in the paper's forest). 0.5 ms exposure (cloudy).
//   plane       an open textured ground plane; goal 6 m ahead.
//   box         the plane with one textured box in the way; goal 6 m ahead.
//   blank_wall  a textured wall behind the start (the vehicle starts facing it) and blank
//               surfaces everywhere else: turning round makes every feature vanish.
// Every world is built (landmarks sampled, Embree scene committed) from the seed. The
// geometry of the random forests depends on the seed as well, so keep it fixed across runs
// that are compared.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sim/world.h"

namespace paplan::sim {

std::vector<std::string> WorldNames();

// The named world, built. An unknown name is InvalidArgument naming the field "world".
Expected<World> MakeWorld(const std::string& name, std::uint64_t seed = 1);

}  // namespace paplan::sim
