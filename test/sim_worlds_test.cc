// Tests of tools/sim/worlds.cc: the catalogue of worlds.
#include "sim/worlds.h"

#include <gtest/gtest.h>

#include <map>

namespace paplan::sim {
namespace {

constexpr double kRadiusTrue = 0.26;  // SPEC §10

// Landmarks per square metre over the primitives with this label.
double Density(const World& w, const std::string& label) {
  double area = 0.0;
  long long n = 0;
  for (std::size_t i = 0; i < w.primitives().size(); ++i)
    if (w.primitives()[i].label == label) area += w.primitives()[i].SurfaceArea();
  for (const Landmark& l : w.landmarks())
    if (w.primitives()[static_cast<std::size_t>(l.primitive)].label == label) ++n;
  return area > 0.0 ? n / area : 0.0;
}

// The smallest clearance along the straight segment a → b.
double SegmentClearance(const World& w, const Vec3& a, const Vec3& b) {
  double c = 1e9;
  for (int i = 0; i <= 400; ++i) c = std::min(c, w.Distance(a + (b - a) * (i / 400.0)));
  return c;
}

TEST(SimWorlds, EveryWorldBuildsWithStartAndGoalInFreeSpace) {
  for (const std::string& name : WorldNames()) {
    Expected<World> w = MakeWorld(name, 1);
    ASSERT_TRUE(w.ok()) << name << ": " << w.status().message();
    EXPECT_EQ(w->name(), name);
    EXPECT_TRUE(w->built());
    EXPECT_GT(w->Distance(w->start), 2 * kRadiusTrue) << name;
    EXPECT_GT(w->Distance(w->goal), 2 * kRadiusTrue) << name;
    EXPECT_GT(w->landmarks().size(), 0u) << name;
    EXPECT_GT(w->triangle_count(), 0) << name;
    EXPECT_GT(w->default_exposure_s, 0.0) << name;
  }
}

TEST(SimWorlds, MissionsMatchThePaper) {
  const World indoor = MakeWorld("indoor").value();
  EXPECT_NEAR((indoor.goal - indoor.start).norm(), 4.0, 1e-12);
  EXPECT_EQ(indoor.goal.z(), 1.2);
  EXPECT_EQ(indoor.default_exposure_s, 8e-3);
  const World road = MakeWorld("road").value();
  EXPECT_NEAR((road.goal - road.start).norm(), 20.0, 1e-12);
  EXPECT_EQ(road.start.z(), 2.0);
  EXPECT_EQ(road.default_exposure_s, 0.05e-3);
  const World forest = MakeWorld("forest").value();
  EXPECT_NEAR((forest.goal - forest.start).norm(), 30.0, 1e-12);
  EXPECT_EQ(forest.default_exposure_s, 0.5e-3);
}

TEST(SimWorlds, IndoorObstaclesBlockTheStraightLine) {
  const World w = MakeWorld("indoor").value();
  EXPECT_LE(SegmentClearance(w, w.start, w.goal), kRadiusTrue);
}

TEST(SimWorlds, RoadFeaturesAreDenseOnTreesAndSparseOnTheRoad) {
  const World w = MakeWorld("road").value();
  const double trees = Density(w, "tree"), road = Density(w, "road");
  EXPECT_GT(trees, 10.0 * road) << "trees " << trees << "/m², road " << road << "/m²";
  // The road itself is free: the straight flight clears everything.
  EXPECT_GT(SegmentClearance(w, w.start, w.goal), 1.0);
  // The forest is on the left (+y) of the road.
  for (const Primitive& p : w.primitives())
    if (p.kind == PrimitiveKind::kCylinder) {
      EXPECT_GT(p.cylinder.base.y(), 3.0);
    }
}

TEST(SimWorlds, ForestTrunksStandInTheWayButLeaveGapsToPass) {
  const World w = MakeWorld("forest").value();
  std::vector<const Cylinder*> trunks;
  for (const Primitive& p : w.primitives())
    if (p.kind == PrimitiveKind::kCylinder) trunks.push_back(&p.cylinder);
  ASSERT_GT(trunks.size(), 30u);
  double narrowest = 1e9;
  for (std::size_t i = 0; i < trunks.size(); ++i)
    for (std::size_t j = i + 1; j < trunks.size(); ++j) {
      const double gap = (trunks[i]->base - trunks[j]->base).head<2>().norm() - trunks[i]->radius - trunks[j]->radius;
      narrowest = std::min(narrowest, gap);
    }
  EXPECT_GT(narrowest, 2 * kRadiusTrue) << "the vehicle fits between any two trunks";
  EXPECT_LE(SegmentClearance(w, w.start, w.goal), kRadiusTrue) << "the straight line hits a trunk";
  EXPECT_GT(Density(w, "forest floor"), Density(w, "tree")) << "the paper's forest floor has more features";
}

TEST(SimWorlds, BlankWallHasFeaturesOnlyBehindTheStart) {
  const World w = MakeWorld("blank_wall").value();
  for (const Landmark& l : w.landmarks()) EXPECT_LT(l.position.x(), w.start.x());
  EXPECT_NEAR(std::cos(w.start_yaw), -1.0, 1e-12) << "the start faces the textured wall";
}

TEST(SimWorlds, AnUnknownNameIsAnErrorThatNamesTheField) {
  Expected<World> w = MakeWorld("moon");
  ASSERT_FALSE(w.ok());
  EXPECT_EQ(w.status().code(), core::StatusCode::kInvalidArgument);
  EXPECT_NE(w.status().message().find("world"), std::string::npos);
  EXPECT_NE(w.status().message().find("moon"), std::string::npos);
}

TEST(SimWorlds, TheSameSeedBuildsTheSameForest) {
  const World a = MakeWorld("forest", 4).value(), b = MakeWorld("forest", 4).value(), c = MakeWorld("forest", 5).value();
  ASSERT_EQ(a.primitives().size(), b.primitives().size());
  for (std::size_t i = 0; i < a.primitives().size(); ++i)
    EXPECT_EQ(a.primitives()[i].cylinder.base, b.primitives()[i].cylinder.base);
  EXPECT_EQ(a.landmarks().size(), b.landmarks().size());
  bool differ = a.primitives().size() != c.primitives().size();
  for (std::size_t i = 0; !differ && i < a.primitives().size(); ++i)
    differ = a.primitives()[i].cylinder.base != c.primitives()[i].cylinder.base;
  EXPECT_TRUE(differ);
}

}  // namespace
}  // namespace paplan::sim
