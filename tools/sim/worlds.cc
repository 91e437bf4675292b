#include "sim/worlds.h"

#include <cmath>
#include <utility>
#include <vector>

#include "sim/random.h"

namespace paplan::sim {

namespace {

// Feature densities, landmarks per m². They are tuned so that the 640×480 VIO camera sees
// about as many features as the paper reports (≈100 indoors, ≈45–55 outdoors).
constexpr double kGroundHalf = 60.0;

struct TreeField {
  Vec2 min, max;        // x-y rectangle of the trunk centres
  double spacing;       // minimum centre distance, m
  double r_min, r_max;  // trunk radius range, m
  double height;        // m
  double density;       // landmarks per m² of bark
  int attempts;         // rejection-sampling draws
  // > 0: also keep this much bark-to-bark distance to every trunk placed here, m.
  double gap = 0.0;
  // > 0: stop once this many trunks are placed (before `attempts` runs out).
  int count = 0;
};

// Trunks placed by rejection sampling (a Poisson-disc-like pattern) around the given fixed
// trunk centres, keeping clear of the keep_clear points by keep_clear_radius.
void AddTrees(World* w, const TreeField& f, std::vector<Vec2> placed, const std::vector<Vec3>& keep_clear,
              double keep_clear_radius, std::uint64_t seed) {
  Rng rng(seed);
  // The radii of the trunks placed here, for f.gap (the fixed trunks only keep f.spacing).
  std::vector<std::pair<Vec2, double>> sampled;
  int added = 0;
  for (int i = 0; i < f.attempts && (f.count <= 0 || added < f.count); ++i) {
    // y before x: the order gcc evaluated the two draws in when they were the two arguments of
    // one constructor call; kept so that the forests stay as they were (SimWorlds pins them).
    const double y = Uniform(rng, f.min.y(), f.max.y());
    const double x = Uniform(rng, f.min.x(), f.max.x());
    const Vec2 c(x, y);
    const double r = Uniform(rng, f.r_min, f.r_max);
    bool ok = true;
    for (const Vec2& q : placed) ok = ok && (q - c).norm() >= f.spacing;
    for (const Vec3& k : keep_clear) ok = ok && (k.head<2>() - c).norm() >= keep_clear_radius;
    if (f.gap > 0.0)
      for (const auto& [q, rq] : sampled) ok = ok && (q - c).norm() >= rq + r + f.gap;
    if (!ok) continue;
    placed.push_back(c);
    sampled.emplace_back(c, r);
    ++added;
    Cylinder cyl;
    cyl.base = Vec3(c.x(), c.y(), 0.0);
    cyl.radius = r;
    cyl.height = f.height;
    w->AddCylinder(cyl, f.density, "tree");
  }
}

World Indoor(std::uint64_t) {
  World w("indoor");
  const double x0 = -1.5, x1 = 6.5, y_half = 2.5, h = 3.0;
  const double xc = 0.5 * (x0 + x1), xh = 0.5 * (x1 - x0);
  w.AddPlane(HorizontalPlane(Vec3(xc, 0.0, 0.0), xh, y_half, true), 1.5, "floor", false);
  w.AddPlane(HorizontalPlane(Vec3(xc, 0.0, h), xh, y_half, false), 0.5, "ceiling", false);
  // Textured walls: posters on the left, plainer on the right.
  w.AddPlane(VerticalPlane(Vec3(xc, y_half, 0.5 * h), -Vec3::UnitY(), xh, 0.5 * h), 7.0, "wall");
  w.AddPlane(VerticalPlane(Vec3(xc, -y_half, 0.5 * h), Vec3::UnitY(), xh, 0.5 * h), 2.5, "wall");
  w.AddPlane(VerticalPlane(Vec3(x1, 0.0, 0.5 * h), -Vec3::UnitX(), y_half, 0.5 * h), 5.0, "wall");
  w.AddPlane(VerticalPlane(Vec3(x0, 0.0, 0.5 * h), Vec3::UnitX(), y_half, 0.5 * h), 5.0, "wall");
  // The obstacles: a tall box off-centre, across the straight line but leaving a way round
  // on its left, and two pillars off the line.
  Box blocker;
  blocker.center = Vec3(2.5, -0.825, 1.1);
  blocker.half = Vec3(0.3, 0.625, 1.1);
  w.AddBox(blocker, 6.0, "box");
  Cylinder pillar;
  pillar.base = Vec3(1.0, 1.9, 0.0);
  pillar.radius = 0.2;
  pillar.height = h;
  w.AddCylinder(pillar, 6.0, "pillar");
  pillar.base = Vec3(3.6, -1.7, 0.0);
  w.AddCylinder(pillar, 6.0, "pillar");
  w.start = Vec3(0.0, 0.0, 1.2);
  w.goal = Vec3(4.0, 0.0, 1.2);
  w.default_exposure_s = 8e-3;
  w.plot_min = Vec2(x0 - 0.2, -y_half - 0.2);
  w.plot_max = Vec2(x1 + 0.2, y_half + 0.2);
  return w;
}

World Road(std::uint64_t seed) {
  World w("road");
  const double road_half = 3.0;
  // The road, grass on the right, the forest floor on the left: three strips of ground.
  w.AddPlane(HorizontalPlane(Vec3(10.0, 0.0, 0.0), kGroundHalf, road_half, true), 0.02, "road", false);
  const double side = 0.5 * (kGroundHalf - road_half);
  w.AddPlane(HorizontalPlane(Vec3(10.0, -road_half - side, 0.0), kGroundHalf, side, true), 0.08, "grass", false);
  w.AddPlane(HorizontalPlane(Vec3(10.0, road_half + side, 0.0), kGroundHalf, side, true), 0.15, "forest floor",
             false);
  TreeField trees{Vec2(-6.0, road_half + 1.5), Vec2(32.0, road_half + 12.0), 2.6, 0.12, 0.3, 9.0, 0.35, 600};
  AddTrees(&w, trees, {}, {}, 0.0, DeriveSeed(seed, 101));
  w.start = Vec3(0.0, 0.0, 2.0);
  w.goal = Vec3(20.0, 0.0, 2.0);
  w.default_exposure_s = 0.05e-3;
  w.plot_min = Vec2(-2.0, -6.0);
  w.plot_max = Vec2(24.0, 16.0);
  return w;
}

// The forest's trunk radii, m (diameters 0.2–0.5 m); forest_dense has the same trunks.
constexpr double kForestRadiusMin = 0.1, kForestRadiusMax = 0.25;

World Forest(std::uint64_t seed) {
  World w("forest");
  const double forest_end = 33.0;
  const double forest_half = 0.5 * (forest_end + kGroundHalf);
  w.AddPlane(HorizontalPlane(Vec3(0.5 * (forest_end - kGroundHalf), 0.0, 0.0), forest_half, kGroundHalf, true), 0.3,
             "forest floor", false);
  w.AddPlane(HorizontalPlane(Vec3(forest_end + 0.5 * kGroundHalf, 0.0, 0.0), 0.5 * kGroundHalf, kGroundHalf, true), 0.05,
             "grass", false);
  TreeField trees{Vec2(2.0, -9.0), Vec2(29.0, 9.0), 2.3, kForestRadiusMin, kForestRadiusMax, 10.0, 0.25, 2000};
  w.start = Vec3(0.0, 0.0, 1.5);
  w.goal = Vec3(30.0, 0.0, 1.5);
  // Two trunks on the straight line, so that no run can fly it blind.
  std::vector<Vec2> fixed{Vec2(9.0, 0.1), Vec2(19.0, -0.15)};
  for (const Vec2& c : fixed) {
    Cylinder cyl;
    cyl.base = Vec3(c.x(), c.y(), 0.0);
    cyl.radius = 0.2;
    cyl.height = trees.height;
    w.AddCylinder(cyl, trees.density, "tree");
  }
  AddTrees(&w, trees, fixed, {w.start, w.goal}, 2.0, DeriveSeed(seed, 102));
  w.default_exposure_s = 0.5e-3;
  w.plot_min = Vec2(-2.0, -10.0);
  w.plot_max = Vec2(32.0, 10.0);
  return w;
}

// A dense forest in the spirit of ethz-asl/forest_gen: about kDenseTreesPerM2 trunks per m² of
// the field (x 2–23 m, y ±10 m), rejection-sampled (Poisson-disc-like) with at least 0.8 m of
// bark between any two trunks (the vehicle's 2 × 0.26 m fits, the planner's 2 × 0.46 m not
// always), and none within 2 m of the start or the goal. `forest_dense` has the forest's trunks,
// diameters 0.2–0.5 m (radii 0.1–0.25 m); `forest_dense_thick` the same field with radii
// 0.2–0.5 m (docs/simulator.md, "Worlds"). Both draw from one seed stream: a seed places their
// trunks alike until the radii differ.
constexpr double kDenseTreesPerM2 = 0.25;

World DenseField(const char* name, double r_min, double r_max, std::uint64_t seed) {
  World w(name);
  const double field_end = 23.0, field_half = 10.0;
  const double floor_end = 28.0;
  const double floor_half = 0.5 * (floor_end + kGroundHalf);
  w.AddPlane(HorizontalPlane(Vec3(0.5 * (floor_end - kGroundHalf), 0.0, 0.0), floor_half, kGroundHalf, true), 0.3,
             "forest floor", false);
  w.AddPlane(HorizontalPlane(Vec3(floor_end + 0.5 * kGroundHalf, 0.0, 0.0), 0.5 * kGroundHalf, kGroundHalf, true),
             0.05, "grass", false);
  TreeField trees{Vec2(2.0, -field_half), Vec2(field_end, field_half), 0.0, r_min, r_max, 10.0, 0.25, 20000};
  trees.gap = 0.8;
  trees.count = static_cast<int>(std::lround(kDenseTreesPerM2 * (field_end - 2.0) * 2.0 * field_half));
  w.start = Vec3(0.0, 0.0, 1.5);
  w.goal = Vec3(25.0, 0.0, 1.5);
  AddTrees(&w, trees, {}, {w.start, w.goal}, 2.0, DeriveSeed(seed, 103));
  w.default_exposure_s = 0.5e-3;
  w.plot_min = Vec2(-2.0, -11.0);
  w.plot_max = Vec2(27.0, 11.0);
  return w;
}

World ForestDense(std::uint64_t seed) {
  return DenseField("forest_dense", kForestRadiusMin, kForestRadiusMax, seed);
}
World ForestDenseThick(std::uint64_t seed) { return DenseField("forest_dense_thick", 0.2, 0.5, seed); }

// A textured ground plane with the goal 6 m ahead.
World GroundPlane(const std::string& name) {
  World w(name);
  w.AddPlane(HorizontalPlane(Vec3(10.0, 0.0, 0.0), kGroundHalf, kGroundHalf, true), 1.0, "ground", false);
  w.start = Vec3(0.0, 0.0, 1.2);
  w.goal = Vec3(6.0, 0.0, 1.2);
  w.plot_min = Vec2(-1.0, -3.0);
  w.plot_max = Vec2(7.0, 3.0);
  return w;
}

World BoxWorld() {
  World w = GroundPlane("box");
  Box b;
  b.center = Vec3(3.0, 0.0, 1.0);
  b.half = Vec3(0.4, 0.6, 1.0);
  w.AddBox(b, 10.0, "box");
  return w;
}

World BlankWall(std::uint64_t) {
  World w("blank_wall");
  w.AddPlane(HorizontalPlane(Vec3(0.0, 0.0, 0.0), 10.0, 10.0, true), 0.0, "floor", false);
  w.AddPlane(VerticalPlane(Vec3(-3.0, 0.0, 2.0), Vec3::UnitX(), 5.0, 2.0), 20.0, "textured wall");
  w.AddPlane(VerticalPlane(Vec3(3.0, 0.0, 2.0), -Vec3::UnitX(), 5.0, 2.0), 0.0, "blank wall");
  w.start = Vec3(0.0, 0.0, 1.2);
  w.start_yaw = M_PI;  // facing the textured wall
  w.goal = Vec3(2.0, 0.0, 1.2);
  w.plot_min = Vec2(-3.5, -3.0);
  w.plot_max = Vec2(3.5, 3.0);
  return w;
}

// The catalogue: WorldNames, WorldCatalogue and MakeWorld all read this table.
struct WorldEntry {
  const char* name;
  World (*build)(std::uint64_t seed);  // the geometry and the mission, before World::Build
  const char* description;
  bool for_tests = false;
};

const WorldEntry kWorlds[] = {
    {"indoor", Indoor,
     "8 × 5 × 3 m room; 4 m to a goal at 1.2 m height round a tall box and two pillars; textured walls "
     "(denser on the left), a sparser floor; 8 ms exposure"},
    {"road", Road,
     "20 m along a road at 2 m height; random trunks on the left (dense features), grass on the right, "
     "an almost blank road; 0.05 ms exposure (sunny)"},
    {"forest", Forest,
     "30 m at 1.5 m height through random tree trunks (two fixed ones on the straight line); the floor has "
     "more features than the trunks; 0.5 ms exposure (cloudy)"},
    {"forest_dense", ForestDense,
     "25 m at 1.5 m height through a dense forest: 0.25 trunks/m² of the forest's trunks (diameter 0.2–0.5 m), "
     "at least 0.8 m apart, clear start and goal; the forest's floor and light (0.5 ms)"},
    {"forest_dense_thick", ForestDenseThick,
     "forest_dense with trunks twice as thick (radius 0.2–0.5 m): narrower gaps, the view filled sooner"},
    {"plane", [](std::uint64_t) { return GroundPlane("plane"); }, "an open textured ground plane; goal 6 m ahead",
     true},
    {"box", [](std::uint64_t) { return BoxWorld(); }, "the plane with one textured box in the way; goal 6 m ahead",
     true},
    {"blank_wall", BlankWall,
     "a textured wall behind the start (the vehicle starts facing it), blank surfaces elsewhere: turning round "
     "loses every feature",
     true},
};

}  // namespace

std::vector<std::string> WorldNames() {
  std::vector<std::string> names;
  for (const WorldEntry& e : kWorlds) names.emplace_back(e.name);
  return names;
}

std::vector<WorldInfo> WorldCatalogue() {
  std::vector<WorldInfo> out;
  for (const WorldEntry& e : kWorlds) out.push_back({e.name, e.description, e.for_tests});
  return out;
}

Expected<World> MakeWorld(const std::string& name, std::uint64_t seed) {
  for (const WorldEntry& e : kWorlds) {
    if (name != e.name) continue;
    World w = e.build(seed);
    Status s = w.Build(seed);
    if (!s.ok()) return s;
    return w;
  }
  std::string names;
  for (const WorldEntry& e : kWorlds) names += (names.empty() ? "" : "|") + std::string(e.name);
  return Status::InvalidArgument("world: must be one of " + names + ", got \"" + name + "\"");
}

}  // namespace paplan::sim
