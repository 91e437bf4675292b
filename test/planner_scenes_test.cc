// The seeded scenes of testing/planner_scenes.h are the same on every compiler: a hash of a few
// of them is pinned (the values gcc 12 gave before the draw order was fixed, so that the tests
// and figures built on them did not change).
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>

#include "testing/planner_scenes.h"

namespace paplan {
namespace {

// FNV-1a over the bytes of the features' coordinates, x y z in order.
std::uint64_t FeatureHash(const std::vector<core::Vec3>& features) {
  std::uint64_t h = 1469598103934665603ull;
  for (const core::Vec3& p : features) {
    for (int i = 0; i < 3; ++i) {
      const double d = p[i];
      unsigned char b[sizeof d];
      std::memcpy(b, &d, sizeof d);
      for (unsigned char c : b) {
        h ^= c;
        h *= 1099511628211ull;
      }
    }
  }
  return h;
}

TEST(PlannerScenes, RoomSceneIsTheSameOnEveryCompiler) {
  const std::pair<std::uint64_t, std::uint64_t> pinned[] = {
      {1, 0x22b189b663e2eb4aull}, {7, 0x2b83aee001b3fa67ull}, {42, 0x014e549d342780c9ull}};
  for (const auto& [seed, hash] : pinned) {
    const scheduler::FrameInput in = testing::RoomScene(seed);
    ASSERT_EQ(in.features.size(), 150u);
    EXPECT_EQ(FeatureHash(in.features), hash) << "seed " << seed;
  }
}

}  // namespace
}  // namespace paplan
