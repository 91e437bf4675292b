// Tests of tools/sim/worlds.cc: the catalogue of worlds.
#include "sim/worlds.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <vector>

#include "sim/depth_camera.h"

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

TEST(SimWorlds, IndoorLeavesAWayRoundTheBoxWideEnoughForThePlanningRadius) {
  constexpr double kRadiusPlan = 0.46;  // SPEC §10
  const World w = MakeWorld("indoor").value();
  const Vec3 beside(2.5, 0.5, 1.2);  // left of the box, at the middle of its depth
  EXPECT_GT(SegmentClearance(w, w.start, beside), kRadiusPlan);
  EXPECT_GT(SegmentClearance(w, beside, w.goal), kRadiusPlan);
}

// The planner's pyramids keep r_plan = 0.46 m from the field of view's walls beyond 1 m, so with
// the SPEC's 160×120 camera they only reach about ±18° sideways of the optical axis: the way
// round must be visible inside that cone from the start, and the box must be in it too.
TEST(SimWorlds, IndoorStartSeesTheBoxAndFreeSpaceBesideItInThePlannersCone) {
  const World w = MakeWorld("indoor").value();
  DepthCameraOptions o;
  o.noise_coeff_per_m = 0.0;
  o.dropout_rate = 0.0;
  const Mat3 R_WB = Mat3::Identity();  // the start faces the goal along +x
  ASSERT_NEAR(std::cos(w.start_yaw), 1.0, 1e-12);
  const DepthFrame d = RenderDepth(w, o, R_WB * o.camera.R_BC, w.start, 1);
  const int v = static_cast<int>(std::lround(o.camera.cy));
  auto column = [&](double degrees_left) {  // camera x is right: left of the axis is u < cx
    return static_cast<int>(std::lround(o.camera.cx - o.camera.fx * std::tan(degrees_left * M_PI / 180.0)));
  };
  double nearest_right = 1e9, nearest_left = 1e9;
  for (double a = 7.0; a <= 16.0; a += 1.0) {
    nearest_left = std::min(nearest_left, static_cast<double>(d.at(column(a), v)));
    nearest_right = std::min(nearest_right, static_cast<double>(d.at(column(-a), v)));
  }
  EXPECT_GT(nearest_left, 4.0) << "free beside the box, on the left, to beyond the goal";
  EXPECT_LT(nearest_right, 2.5) << "the box fills the right of the cone";
  EXPECT_GT(nearest_right, 2.0) << "more than the 1.5 m minimum sample depth away, with room to stop";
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

// forest_dense (docs/simulator.md, "Worlds"): 0.25 trunks per m² of its field (x 2–23 m, y ±10 m),
// the forest's diameters 0.2–0.5 m (forest_dense_thick: radii 0.2–0.5 m), at least 0.8 m of bark
// between two trunks, 2 m clear round the start and the goal, and the straight line blocked, for
// every seed tried.
TEST(SimWorlds, TheDenseForestHasAQuarterTrunkPerSquareMetreWithGapsAndAClearStartAndGoal) {
  struct Field {
    const char* world;
    double r_min, r_max;
  };
  for (const Field& field : {Field{"forest_dense", 0.1, 0.25}, Field{"forest_dense_thick", 0.2, 0.5}}) {
    for (std::uint64_t seed : {1, 2, 3}) {
      const World w = MakeWorld(field.world, seed).value();
      std::vector<const Cylinder*> trunks;
      for (const Primitive& p : w.primitives())
        if (p.kind == PrimitiveKind::kCylinder) trunks.push_back(&p.cylinder);
      EXPECT_EQ(trunks.size(), 105u) << "0.25 / m² over 21 m × 20 m, " << field.world << " " << seed;
      double narrowest = 1e9, r_lo = 1e9, r_hi = 0.0;
      for (std::size_t i = 0; i < trunks.size(); ++i) {
        const Cylinder& c = *trunks[i];
        r_lo = std::min(r_lo, c.radius);
        r_hi = std::max(r_hi, c.radius);
        EXPECT_GE(c.base.x(), 2.0);
        EXPECT_LE(c.base.x(), 23.0);
        EXPECT_LE(std::abs(c.base.y()), 10.0);
        EXPECT_GE((c.base - w.start).head<2>().norm(), 2.0) << field.world << " " << seed;
        EXPECT_GE((c.base - w.goal).head<2>().norm(), 2.0) << field.world << " " << seed;
        for (std::size_t j = i + 1; j < trunks.size(); ++j)
          narrowest = std::min(narrowest, (c.base - trunks[j]->base).head<2>().norm() - c.radius - trunks[j]->radius);
      }
      // The radii fill their range: within it, and the extremes of 105 uniform draws near its ends.
      EXPECT_GE(r_lo, field.r_min);
      EXPECT_LE(r_hi, field.r_max);
      EXPECT_LT(r_lo, field.r_min + 0.1 * (field.r_max - field.r_min)) << field.world << " " << seed;
      EXPECT_GT(r_hi, field.r_max - 0.1 * (field.r_max - field.r_min)) << field.world << " " << seed;
      EXPECT_GE(narrowest, 0.8) << field.world << " " << seed;
      EXPECT_LE(SegmentClearance(w, w.start, w.goal), kRadiusTrue)
          << "the straight line hits a trunk, " << field.world << " " << seed;
      EXPECT_GT(Density(w, "forest floor"), 0.25);
    }
    const World dense = MakeWorld(field.world).value();
    EXPECT_NEAR((dense.goal - dense.start).norm(), 25.0, 1e-12);
    EXPECT_EQ(dense.default_exposure_s, 0.5e-3);
  }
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

// FNV-1a over the bits of every trunk's centre (x, y) and radius, in primitive order.
std::uint64_t TrunkHash(const World& w, int* trunks) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  *trunks = 0;
  for (const Primitive& p : w.primitives()) {
    if (p.kind != PrimitiveKind::kCylinder) continue;
    ++*trunks;
    for (double v : {p.cylinder.base.x(), p.cylinder.base.y(), p.cylinder.radius}) {
      std::uint64_t bits;
      std::memcpy(&bits, &v, sizeof bits);
      for (int i = 0; i < 8; ++i) h = (h ^ ((bits >> (8 * i)) & 0xffu)) * 0x100000001b3ull;
    }
  }
  return h;
}

// The seeded forests are pinned: a compiler, a standard library or a change to the sampling
// that moves one trunk fails here, instead of silently flying compared results through other
// forests. The values are those of worlds.cc's draw order (AddTrees draws y before x), built
// with gcc 12.
TEST(SimWorlds, TheSeededForestsArePinned) {
  struct Pin {
    const char* world;
    std::uint64_t seed;
    int trunks;
    std::uint64_t hash;
  };
  const Pin pins[] = {{"forest", 1, 63, 0x0b6ef02a6dbc9f38ull},       {"forest", 2, 65, 0x82bf144bbb941d00ull},
                      {"road", 1, 40, 0xf48a181c0e95ab50ull},         {"forest_dense", 1, 105, 0xc54887bd3aecdd4full},
                      {"forest_dense", 2, 105, 0x179d7f7225756839ull},
                      {"forest_dense_thick", 1, 105, 0xccc2a7c246f526d9ull},
                      {"forest_dense_thick", 2, 105, 0x28ea2f0f1ea0d717ull}};
  for (const Pin& pin : pins) {
    int trunks = 0;
    const std::uint64_t hash = TrunkHash(MakeWorld(pin.world, pin.seed).value(), &trunks);
    EXPECT_EQ(trunks, pin.trunks) << pin.world << " " << pin.seed;
    EXPECT_EQ(hash, pin.hash) << pin.world << " " << pin.seed << std::hex << ": 0x" << hash;
  }
}

TEST(SimWorlds, TheCatalogueNamesAndDescribesEveryWorldOnce) {
  const std::vector<WorldInfo> catalogue = WorldCatalogue();
  const std::vector<std::string> names = WorldNames();
  ASSERT_EQ(catalogue.size(), names.size());
  std::map<std::string, int> seen;
  for (std::size_t i = 0; i < names.size(); ++i) {
    EXPECT_EQ(catalogue[i].name, names[i]);
    EXPECT_FALSE(catalogue[i].description.empty()) << names[i];
    EXPECT_EQ(++seen[names[i]], 1) << names[i];
    EXPECT_EQ(MakeWorld(names[i]).value().name(), names[i]);
  }
  for (const char* paper : {"indoor", "road", "forest"}) EXPECT_EQ(seen.count(paper), 1u) << paper;
  // The test worlds are marked, the scenes are not.
  for (const WorldInfo& w : catalogue) {
    const bool small = w.name == "plane" || w.name == "box" || w.name == "blank_wall";
    EXPECT_EQ(w.for_tests, small) << w.name;
  }
  // The error lists the catalogue.
  const std::string message = MakeWorld("moon").status().message();
  for (const std::string& n : names) EXPECT_NE(message.find(n), std::string::npos) << n;
}

}  // namespace
}  // namespace paplan::sim
