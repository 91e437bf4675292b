// The exact trajectory-in-pyramids check and the shared pyramid set (core/collision_checker.h).
// Oracles: dense sampling of the trajectory for the root-based steps, and Embree
// (kernels/depth_mesh.h) for the verdicts on hand-built, random RAPPIDS and real depth images.
#include "paplan/core/collision_checker.h"

#include <gtest/gtest.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <functional>
#include <random>
#include <tuple>

#include "paplan/core/candidate_sampler.h"
#include "paplan/kernels/depth_mesh.h"
#include "testing/depth_scenes.h"
#include "testing/random_trajectories.h"
#include "testing/rappids_scenes.h"
#include "testing/real_frames.h"

namespace paplan::core {
namespace {

using collision_detail::Section;

using testing::RappidsCamera;

DepthImage Scene(const Camera& cam, const std::function<float(int, int)>& depth) {
  return testing::SceneFromFunction(cam, depth);
}

CollisionConfig Config(double r = 0.46, double l = 1.0) {
  CollisionConfig c;
  c.pyramid.radius = r;
  c.pyramid.min_check_depth = l;
  return c;
}

using testing::MakePyramid;

// A trajectory from the camera centre, with the given start velocity, to rest at pf (camera frame).
Trajectory FromCamera(const Vec3& v0, const Vec3& pf, double T, const Vec3& a0 = Vec3::Zero()) {
  return Trajectory::MinJerk(Vec3::Zero(), v0, a0, pf, T);
}

// A straight trajectory along the ray of pixel (u, v) to rest at depth z: it projects onto that
// one pixel, so its answer follows from the scene's geometry alone.
Trajectory Radial(const Camera& cam, double u, double v, double z, double T = 2.5) {
  const Vec3 pf = cam.Deproject(u, v, z);
  return Trajectory::MinJerk(Vec3::Zero(), pf.normalized(), Vec3::Zero(), pf, T);
}

// Samples at depth ≥ l, dense in time.
std::vector<double> DenseTimes(const Trajectory& traj, int n = 4000) {
  std::vector<double> t;
  for (int k = 0; k <= n; ++k) t.push_back(traj.duration() * k / n);
  return t;
}

// ---------------------------------------------------------------- monotonic sections and roots

TEST(DepthSections, SplitAtTheTurnsOfDepthAndClipAtTheMinimumCheckDepth) {
  std::mt19937_64 rng(31);
  testing::TrajectoryDraw draw;
  int turned = 0;
  for (int trial = 0; trial < 1500; ++trial) {
    const Trajectory traj = testing::RandomTrajectory(rng, draw);
    const double l = 1.0;
    Section fast[collision_detail::kMaxSections], ref[collision_detail::kMaxSections];
    const int n = collision_detail::DepthSections(traj, l, fast);
    const int m = collision_detail::DepthSectionsReference(traj, l, ref);
    ASSERT_EQ(n, m) << "trial " << trial;
    turned += n > 1;
    for (int i = 0; i < n; ++i) {
      EXPECT_NEAR(fast[i].t_deep, ref[i].t_deep, 1e-7);
      EXPECT_NEAR(fast[i].t_shallow, ref[i].t_shallow, 1e-7);
    }
    // Oracle: on a dense grid, Z is monotonic inside every section, the deep end is its deepest
    // point, every sample at depth ≥ l lies in some section, and sections leave out only Z < l.
    for (double t : DenseTimes(traj, 2000)) {
      const double z = traj.Position(t).z();
      bool covered = false;
      for (int i = 0; i < n; ++i) {
        const double lo = std::min(fast[i].t_shallow, fast[i].t_deep), hi = std::max(fast[i].t_shallow, fast[i].t_deep);
        if (t >= lo - 1e-9 && t <= hi + 1e-9) {
          covered = true;
          EXPECT_LE(z, traj.Position(fast[i].t_deep).z() + 1e-9) << "trial " << trial;
        }
      }
      if (z >= l + 1e-9) {
        EXPECT_TRUE(covered) << "trial " << trial << " t " << t;
      }
    }
    for (int i = 0; i < n; ++i) EXPECT_GE(traj.Position(fast[i].t_deep).z(), l);
  }
  EXPECT_GT(turned, 100);  // the draw includes trajectories whose depth turns
}

TEST(NearestCrossing, AgreesWithTheReferenceRootsAndWithDenseSampling) {
  const Camera cam = RappidsCamera();
  std::mt19937_64 rng(32);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  int crossings = 0, inside = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const int x0 = 20 + static_cast<int>(u01(rng) * 50), y0 = 15 + static_cast<int>(u01(rng) * 40);
    const Pyramid P = MakePyramid(cam, x0, x0 + 10 + static_cast<int>(u01(rng) * 60), y0,
                                  y0 + 10 + static_cast<int>(u01(rng) * 40), 10.0);
    const Vec3 pf = cam.Deproject(P.x0 + 2.0 + u01(rng) * (P.x1 - P.x0 - 3.0), P.y0 + 2.0 + u01(rng) * (P.y1 - P.y0 - 3.0),
                                  1.5 + 2.0 * u01(rng));
    const Vec3 v0(2.0 * (u01(rng) - 0.5), 2.0 * (u01(rng) - 0.5), 4.0 * u01(rng));
    const Trajectory traj = FromCamera(v0, pf, 1.0 + 2.0 * u01(rng), Vec3(0.0, 10.0 * (u01(rng) - 0.5), 0.0));
    Section s[collision_detail::kMaxSections];
    const int n = collision_detail::DepthSections(traj, 1.0, s);
    if (n == 0 || !P.ContainsWithBuffer(traj.Position(s[n - 1].t_deep))) continue;
    const Section& sec = s[n - 1];
    double t_fast = 0, t_ref = 0;
    const bool f_fast = collision_detail::NearestCrossing(traj, P, sec, &t_fast);
    const bool f_ref = collision_detail::NearestCrossingReference(traj, P, sec, &t_ref);
    ASSERT_EQ(f_fast, f_ref) << "trial " << trial;
    if (f_fast) {
      EXPECT_NEAR(t_fast, t_ref, 1e-7) << "trial " << trial;
    }
    // Oracle: walk from the deep end towards the shallow end; the first sample outside P's
    // lateral faces comes just after the crossing (within one step), none comes before it.
    const int steps = 20000;
    double first_out = std::nan("");
    for (int k = 0; k <= steps; ++k) {
      const double t = sec.t_deep + (sec.t_shallow - sec.t_deep) * k / steps;
      const Vec3 p = traj.Position(t);
      bool in = true;
      for (int f = 0; f < 4; ++f) in = in && P.Face(f, p) >= -1e-12;
      if (!in) {
        first_out = t;
        break;
      }
    }
    const double step = std::fabs(sec.t_shallow - sec.t_deep) / steps;
    if (std::isnan(first_out)) {
      ++inside;
      // Sampling may miss a crossing that dips out for less than a step, never the reverse.
      if (f_fast) {
        bool dips = false;
        for (int f = 0; f < 4; ++f) dips = dips || P.Face(f, traj.Position(t_fast)) < 1e-9;
        EXPECT_TRUE(dips) << "trial " << trial;
      }
    } else {
      ++crossings;
      ASSERT_TRUE(f_fast) << "trial " << trial << ": sampling left P at " << first_out;
      EXPECT_LE(std::fabs(t_fast - first_out), step + 1e-9) << "trial " << trial;
    }
  }
  std::printf("nearest crossing: %d sections cross a face, %d stay inside\n", crossings, inside);
  EXPECT_GT(crossings, 200);
  EXPECT_GT(inside, 200);
}

TEST(CheckAgainst, AcceptedTrajectoriesLieInTheUnionAtEveryDenseSample) {
  const Camera cam = RappidsCamera();
  std::mt19937_64 rng(33);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  int accepted = 0, rejected = 0, disagree = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    std::vector<Pyramid> set;
    const int count = 1 + static_cast<int>(u01(rng) * 4);
    for (int k = 0; k < count; ++k) {
      const int x0 = 10 + static_cast<int>(u01(rng) * 90), y0 = 10 + static_cast<int>(u01(rng) * 60);
      set.push_back(MakePyramid(cam, x0, x0 + 8 + static_cast<int>(u01(rng) * 50), y0,
                                y0 + 8 + static_cast<int>(u01(rng) * 40), 1.5 + 3.0 * u01(rng)));
    }
    const Vec3 pf = cam.Deproject(30.0 + 100.0 * u01(rng), 20.0 + 80.0 * u01(rng), 1.5 + 2.0 * u01(rng));
    const Trajectory traj =
        FromCamera(Vec3(u01(rng) - 0.5, u01(rng) - 0.5, 3.0 * u01(rng)), pf, 1.0 + 2.0 * u01(rng));
    const bool fast = CheckAgainst(traj, set, 1.0);
    const bool ref = CheckAgainst(traj, set, 1.0, 64, true);
    // Roots agree to rounding; a crossing point that lands exactly on another pyramid's buffer
    // may still tip the two apart. Both verdicts must be sound, and disagreements rare.
    disagree += fast != ref;
    if (!fast && !ref) {
      ++rejected;
      continue;
    }
    ++accepted;
    for (double t : DenseTimes(traj)) {
      const Vec3 p = traj.Position(t);
      if (p.z() < 1.0) continue;
      bool in = false;
      for (const Pyramid& P : set) {
        bool faces = p.z() <= P.base + 1e-9;
        for (int f = 0; f < 4; ++f) faces = faces && P.Face(f, p) >= -1e-9;
        in = in || faces;
      }
      ASSERT_TRUE(in) << "trial " << trial << " t " << t << " p " << p.transpose();
    }
  }
  EXPECT_LE(disagree, 10);
  std::printf("fixed pyramid sets: %d fast/reference disagreements\n", disagree);
  std::printf("fixed pyramid sets: %d accepted, %d rejected\n", accepted, rejected);
  EXPECT_GT(accepted, 100);
}

TEST(CheckAgainst, OnePyramidAcceptsExactlyTheTrajectoriesInsideIt) {
  const Camera cam = RappidsCamera();
  const std::vector<Pyramid> one{MakePyramid(cam, 50, 110, 40, 80, 3.0)};
  std::mt19937_64 rng(34);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  int in_count = 0, out_count = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const Vec3 pf = cam.Deproject(52.0 + 56.0 * u01(rng), 42.0 + 36.0 * u01(rng), 1.2 + 1.7 * u01(rng));
    const Trajectory traj =
        FromCamera(Vec3(3.0 * (u01(rng) - 0.5), 3.0 * (u01(rng) - 0.5), 3.0 * u01(rng)), pf, 1.0 + 2.0 * u01(rng));
    // The least face or base clearance along the trajectory (metres, through unit normals):
    // clearly inside above +1 mm, clearly outside below −1 mm, else too close to call.
    double least = 1e300;
    for (double t : DenseTimes(traj)) {
      const Vec3 p = traj.Position(t);
      if (p.z() < 1.0) continue;
      least = std::min(least, one[0].base - p.z());
      for (int f = 0; f < 4; ++f) least = std::min(least, one[0].Face(f, p) / one[0].FaceNormal(f).norm());
    }
    if (std::fabs(least) < 1e-3) continue;
    const bool all_in = least > 0.0;
    // The deep ends must be found in the buffered pyramid; with one pyramid a deep end in the
    // 1-pixel buffer is rejected though inside, so compare only where they are deeper inside.
    const bool accepted = CheckAgainst(traj, one, 1.0);
    if (accepted) {
      EXPECT_TRUE(all_in) << "trial " << trial;
    }
    Section s[collision_detail::kMaxSections];
    const int n = collision_detail::DepthSections(traj, 1.0, s);
    bool deep_ends_in = true;
    for (int i = 0; i < n; ++i) deep_ends_in = deep_ends_in && one[0].ContainsWithBuffer(traj.Position(s[i].t_deep));
    if (deep_ends_in) {
      EXPECT_EQ(accepted, all_in) << "trial " << trial;
    }
    (all_in ? in_count : out_count) += 1;
  }
  std::printf("one pyramid: %d trajectories inside, %d leave it\n", in_count, out_count);
  EXPECT_GT(in_count, 300);
  EXPECT_GT(out_count, 300);
}

// ---------------------------------------------------------------- hand-built scenes, with Embree

struct Verdicts {
  bool pyramids, embree;
};

Verdicts Judge(const DepthImage& depth, const Camera& cam, const Trajectory& traj, double r = 0.46, double l = 1.0) {
  PyramidSet set(depth, cam, Config(r, l));
  kernels::DepthMeshParams mp;
  mp.min_check_depth = l;
  auto mesh = kernels::DepthMesh::Build(depth, cam, mp);
  EXPECT_TRUE(mesh.ok()) << mesh.status().message();
  const bool pyramids = set.Check(traj).free;
  const kernels::TrajectoryCheck e = mesh.value()->CheckTrajectory(traj, r, r / 4.0);
  if (pyramids) {
    EXPECT_TRUE(e.free_within_tolerance()) << "false accept, violation " << e.max_violation_m;
  }
  return {pyramids, e.free};
}

// The pyramids and Embree both find this trajectory free (or both find it colliding).
void ExpectBoth(bool free, const DepthImage& depth, const Camera& cam, const Trajectory& traj, const char* what,
                double r = 0.46) {
  const Verdicts v = Judge(depth, cam, traj, r, 1.0);
  EXPECT_EQ(v.pyramids, free) << what << ": pyramids";
  EXPECT_EQ(v.embree, free) << what << ": Embree";
}

TEST(PyramidCheck, RejectsTrajectoryThroughWall) {
  const Camera cam = RappidsCamera();
  const DepthImage wall = Scene(cam, [](int, int) { return 2.5f; });
  ExpectBoth(false, wall, cam, Radial(cam, 80, 60, 3.2), "through");
  ExpectBoth(true, wall, cam, Radial(cam, 80, 60, 1.8), "before");
  // Grazing: stopping 0.44 m before the wall is inside the 0.46 m radius, 0.6 m is not.
  ExpectBoth(false, wall, cam, Radial(cam, 80, 60, 2.06), "graze");
  ExpectBoth(true, wall, cam, Radial(cam, 80, 60, 1.9), "clear");
}

TEST(PyramidCheck, RejectsTrajectoryThroughPoleAndAcceptsOneAroundIt) {
  const Camera cam = RappidsCamera();
  // A pole 0.2 m wide (11 px at 2 m) straight ahead at 2 m, background far.
  const DepthImage pole = Scene(cam, [](int u, int) { return (u >= 75 && u <= 85) ? 2.0f : 0.0f; });
  ExpectBoth(false, pole, cam, Radial(cam, 80, 60, 3.0), "through");
  // Around: past the pole 0.5 m right of its edge (more than r), then on to 2.8 m.
  ExpectBoth(true, pole, cam, Radial(cam, 110, 60, 2.8), "around");
  // Grazing: beside the pole at its depth, 0.2 m from its edge (less than r): both reject.
  ExpectBoth(false, pole, cam, Radial(cam, 95, 60, 2.0), "graze");
  // Curving around it from the left of the view to the right behind it: the pyramids need
  // several of their kind, and Embree agrees that nothing comes within r.
  const Trajectory curve = FromCamera(Vec3(-0.3, 0.0, 1.5), cam.Deproject(110, 60, 2.9), 2.5);
  const Verdicts c = Judge(pole, cam, curve);
  if (c.pyramids) {
    EXPECT_TRUE(c.embree);
  }
}

TEST(PyramidCheck, BoxIsAvoidedOnlyWithItsRadius) {
  const Camera cam = RappidsCamera();
  // A box 0.4 m × 0.4 m at 1.8 m, left of centre, a far background.
  const DepthImage box =
      Scene(cam, [](int u, int v) { return (u >= 50 && u <= 71 && v >= 49 && v <= 70) ? 1.8f : 0.0f; });
  ExpectBoth(false, box, cam, Radial(cam, 60, 60, 3.0), "into");
  ExpectBoth(true, box, cam, Radial(cam, 105, 60, 2.5), "clear");
  ExpectBoth(true, box, cam, Radial(cam, 62, 60, 1.2), "front");  // stops 0.6 m before it
  ExpectBoth(false, box, cam, Radial(cam, 80, 60, 2.2), "beside");  // 0.16 m beside its edge
}

TEST(PyramidCheck, GapJustWiderThanTheVehiclePassesAndJustNarrowerDoesNot) {
  // A wide camera so that the gap is inside the view with room to spare.
  Camera cam = RappidsCamera();
  cam.fx = cam.fy = 60.0;
  const double r = 0.26, depth_wall = 2.5;
  auto gap_scene = [&](double gap_m) {
    // Two walls at 2.5 m with a vertical slot of width gap_m centred on the optical axis.
    return Scene(cam, [&](int u, int) {
      const double x = (u - cam.cx) * depth_wall / cam.fx;
      return std::fabs(x) < 0.5 * gap_m ? 0.0f : static_cast<float>(depth_wall);
    });
  };
  const Trajectory through = Radial(cam, cam.cx, cam.cy, 4.5, 3.0);
  // 2r = 0.52 m. Just narrower: the nearest wall pixels are 0.25 m from the path, inside r.
  ExpectBoth(false, gap_scene(0.50), cam, through, "narrow", r);
  // Just wider: 0.62 m leaves the wall pixels 0.33 m away (a pixel is 4.2 cm here); the
  // pyramid then needs the path's pixel and a pixel of buffer on each side, and gets them.
  ExpectBoth(true, gap_scene(0.62), cam, through, "wide", r);
}

// ---------------------------------------------------------------- the shared set

TEST(PyramidSet, BuildBudgetAndCapacityStopNewPyramids) {
  const Camera cam = RappidsCamera();
  const DepthImage free = Scene(cam, [](int, int) { return 0.0f; });
  const Trajectory traj = FromCamera(Vec3(0, 0, 1), cam.Deproject(80, 60, 2.0), 2.0);
  CollisionConfig none = Config();
  none.max_build_seconds = 0.0;
  PyramidSet a(free, cam, none);
  EXPECT_FALSE(a.Check(traj).free);
  EXPECT_EQ(a.size(), 0);
  CollisionConfig capped = Config();
  capped.max_pyramids = 0;
  PyramidSet b(free, cam, capped);
  EXPECT_FALSE(b.Check(traj).free);
  PyramidSet c(free, cam, Config());
  const CollisionVerdict v = c.Check(traj);
  EXPECT_TRUE(v.free);
  EXPECT_EQ(v.pyramids_built, 1);
  EXPECT_EQ(c.size(), 1);
  const CollisionVerdict again = c.Check(traj);  // the shared pyramid serves the next candidate
  EXPECT_TRUE(again.free);
  EXPECT_EQ(again.pyramids_built, 0);
}

TEST(PyramidSet, CheckWorldMapsTheTrajectoryIntoTheCaptureFrame) {
  const Camera cam = RappidsCamera();
  const DepthImage wall = Scene(cam, [](int, int) { return 2.5f; });
  PyramidSet set(wall, cam, Config());
  // The camera looks along world +x from (1, 2, 3): camera z = world x, camera x = world −y.
  Mat3 R_WC;
  R_WC.col(0) = Vec3(0, -1, 0);
  R_WC.col(1) = Vec3(0, 0, -1);
  R_WC.col(2) = Vec3(1, 0, 0);
  const Vec3 t_WC(1, 2, 3);
  set.SetCameraPose(R_WC, t_WC);
  auto world = [&](const Vec3& c) { return Vec3(R_WC * c + t_WC); };
  const Trajectory before = Trajectory::MinJerk(t_WC, R_WC * Vec3(0, 0, 1), Vec3::Zero(), world(Vec3(0, 0, 1.8)), 2.0);
  const Trajectory through = Trajectory::MinJerk(t_WC, R_WC * Vec3(0, 0, 1), Vec3::Zero(), world(Vec3(0, 0, 3.2)), 2.0);
  EXPECT_TRUE(set.CheckWorld(before).free);
  EXPECT_FALSE(set.CheckWorld(through).free);
}

std::vector<Trajectory> RappidsCandidates(const testing::RappidsScene& scene, int n, std::uint64_t seed) {
  return scene.Candidates(n, seed, testing::RappidsSceneSpec{}.candidates);
}

TEST(PyramidSet, DeferredPublishingGivesTheSameVerdictsForAnyThreadCount) {
  testing::RappidsSceneGenerator gen(41);
  for (int s = 0; s < 5; ++s) {
    const testing::RappidsScene scene = gen.Next();
    const DepthImage depth = scene.Depth(testing::RappidsPolicy());
    const std::vector<Trajectory> cands = RappidsCandidates(scene, 2000, 100 + s);
    auto run = [&](int threads) {
      CollisionConfig cfg = Config();
      cfg.publish = PublishMode::kDeferred;
      PyramidSet set(depth, scene.camera, cfg);
      std::vector<int> verdict(cands.size()), built(cands.size());
      tbb::task_arena arena(threads);
      const int batch = 64;
      for (std::size_t b0 = 0; b0 < cands.size(); b0 += batch) {
        const std::size_t b1 = std::min(cands.size(), b0 + batch);
        arena.execute([&] {
          tbb::parallel_for(b0, b1, [&](std::size_t i) {
            const CollisionVerdict v = set.Check(cands[i], i);
            verdict[i] = v.free;
            built[i] = v.pyramids_built;
          });
        });
        set.Publish();
      }
      std::vector<std::array<double, 5>> pyramids;
      for (int i = 0; i < set.size(); ++i) {
        const Pyramid& P = set.pyramid(i);
        pyramids.push_back({double(P.x0), double(P.x1), double(P.y0), double(P.y1), P.base});
      }
      return std::make_tuple(verdict, built, pyramids);
    };
    const auto one = run(1), four = run(4);
    EXPECT_EQ(std::get<0>(one), std::get<0>(four)) << "scene " << s;
    EXPECT_EQ(std::get<1>(one), std::get<1>(four)) << "scene " << s;
    EXPECT_EQ(std::get<2>(one), std::get<2>(four)) << "scene " << s;
  }
}

TEST(PyramidSet, ImmediatePublishingFromManyThreadsStaysSound) {
  testing::RappidsSceneGenerator gen(42);
  int accepted = 0;
  for (int s = 0; s < 10; ++s) {
    const testing::RappidsScene scene = gen.Next();
    const DepthImage depth = scene.Depth(testing::RappidsPolicy());
    testing::RappidsSceneSpec spec;
    spec.candidates.depth_min = 1.2;
    const std::vector<Trajectory> cands = scene.Candidates(3000, 200 + s, spec.candidates);
    PyramidSet set(depth, scene.camera, Config());
    std::vector<char> free(cands.size());
    tbb::task_arena arena(4);
    arena.execute([&] {
      tbb::parallel_for(std::size_t{0}, cands.size(), [&](std::size_t i) { free[i] = set.Check(cands[i]).free; });
    });
    // Every accepted trajectory is inside the union of the final set (which holds every pyramid
    // any check used), by the fixed-set check; and the set is within its capacity.
    std::vector<Pyramid> all;
    for (int i = 0; i < set.size(); ++i) all.push_back(set.pyramid(i));
    auto mesh = kernels::DepthMesh::Build(depth, scene.camera, {});
    ASSERT_TRUE(mesh.ok());
    for (std::size_t i = 0; i < cands.size(); ++i) {
      if (!free[i]) continue;
      ++accepted;
      EXPECT_TRUE(mesh.value()->CheckTrajectory(cands[i], 0.46, 0.46 / 4).free_within_tolerance());
    }
    EXPECT_LE(set.size(), Config().max_pyramids);
  }
  EXPECT_GT(accepted, 20);
}

// ---------------------------------------------------------------- soundness against Embree

// Half of a scene's candidates as RAPPIDS draws them, half with end points in the window where
// the pyramids can accept.
std::vector<Trajectory> SoundnessCandidates(const testing::RappidsScene& scene, int n, std::mt19937_64& rng) {
  std::vector<Trajectory> out = RappidsCandidates(scene, n / 2, rng());
  for (const Trajectory& t : scene.WindowCandidates(n - n / 2, rng())) out.push_back(t);
  return out;
}

TEST(PyramidSoundness, NoFalseAcceptOnTenThousandRappidsScenes) {
  const int kScenes = 10000, kPerScene = 4;
  const std::uint64_t kSeed = 2020;
  struct Tally {
    long accepted = 0, false_accepts = 0, embree_free_rejected = 0, rejected = 0;
    double max_violation = 0.0;
  };
  std::vector<Tally> tallies(kScenes);
  tbb::parallel_for(0, kScenes, [&](int s) {
    // Each scene has its own seeds, so the result does not depend on the thread schedule.
    testing::RappidsSceneGenerator gen(kSeed + static_cast<std::uint64_t>(s));
    const testing::RappidsScene scene = gen.Next();
    const DepthImage depth = scene.Depth(testing::RappidsPolicy());
    PyramidSet set(depth, scene.camera, Config());
    std::mt19937_64 rng(kSeed * 7 + static_cast<std::uint64_t>(s));
    const std::vector<Trajectory> cands = SoundnessCandidates(scene, kPerScene, rng);
    std::vector<char> free(cands.size());
    bool any = false;
    for (std::size_t i = 0; i < cands.size(); ++i) any = (free[i] = set.Check(cands[i]).free) || any;
    Tally& t = tallies[static_cast<std::size_t>(s)];
    if (!any) {
      t.rejected = static_cast<long>(cands.size());
      return;
    }
    kernels::DepthMeshParams mp;
    mp.quality = RTC_BUILD_QUALITY_LOW;
    auto mesh = kernels::DepthMesh::Build(depth, scene.camera, mp);
    for (std::size_t i = 0; i < cands.size(); ++i) {
      if (!free[i]) {
        ++t.rejected;
        continue;
      }
      ++t.accepted;
      const kernels::TrajectoryCheck e = mesh.value()->CheckTrajectory(cands[i], 0.46, 0.46 / 4);
      t.max_violation = std::max(t.max_violation, e.max_violation_m);
      if (!e.free_within_tolerance()) ++t.false_accepts;
    }
  });
  Tally sum;
  for (const Tally& t : tallies) {
    sum.accepted += t.accepted;
    sum.rejected += t.rejected;
    sum.false_accepts += t.false_accepts;
    sum.max_violation = std::max(sum.max_violation, t.max_violation);
  }
  std::printf("RAPPIDS scenes: %d scenes (seed %llu), %ld accepted, %ld rejected, false accepts %ld, "
              "largest violation %.4f m\n",
              kScenes, static_cast<unsigned long long>(kSeed), sum.accepted, sum.rejected, sum.false_accepts,
              sum.max_violation);
  EXPECT_EQ(sum.false_accepts, 0);
  EXPECT_GT(sum.accepted, 1000);
}

TEST(PyramidSoundness, ConservativenessOnRappidsScenesIsLogged) {
  // Every candidate verified, so that Embree-free rejects are counted too.
  long both_free = 0, false_accept = 0, conservative = 0, both_collide = 0;
  testing::RappidsSceneGenerator gen(77);
  std::mt19937_64 rng(78);
  for (int s = 0; s < 200; ++s) {
    const testing::RappidsScene scene = gen.Next();
    const DepthImage depth = scene.Depth(testing::RappidsPolicy());
    PyramidSet set(depth, scene.camera, Config());
    auto mesh = kernels::DepthMesh::Build(depth, scene.camera, {});
    for (const Trajectory& traj : SoundnessCandidates(scene, 20, rng)) {
      const bool p = set.Check(traj).free;
      const kernels::TrajectoryCheck e = mesh.value()->CheckTrajectory(traj, 0.46, 0.46 / 4);
      if (p) (e.free_within_tolerance() ? both_free : false_accept) += 1;
      else (e.free ? conservative : both_collide) += 1;
    }
  }
  std::printf("RAPPIDS scenes, 200 x 20: both free %ld, false accept %ld, conservative reject %ld, both collide "
              "%ld; conservativeness %.3f\n",
              both_free, false_accept, conservative, both_collide, double(both_free) / double(both_free + conservative));
  EXPECT_EQ(false_accept, 0);
  EXPECT_GT(both_free, 0);
}

TEST(PyramidSoundness, NoFalseAcceptOnTheRealFrames) {
  ASSERT_TRUE(testing::HaveRealFrames()) << "no real RGB-D frames at " << testing::RealFramesDir();
  Camera cam = testing::RealFrameCamera();
  cam.R_BC = Mat3::Identity();
  // The SPEC defaults (r = 0.46 m, l = 1 m) leave no free space in this 640×480, f = 585 view
  // (the field-of-view window is empty), so the frames are checked with the true radius 0.26 m:
  // the no-return pixels (12 %) as `max_range`, and as the default `occupied` 0.5 m obstacles.
  struct Run {
    InvalidDepthPolicy policy;
    long both_free = 0, false_accept = 0, conservative = 0, both_collide = 0;
    double max_violation = 0.0;
  };
  std::vector<Run> runs{{InvalidDepthPolicy::kMaxRange}, {InvalidDepthPolicy::kOccupied}};
  const double r = 0.26;
  std::mt19937_64 rng(51);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int frames = 0;
  for (int f = testing::kFirstRealFrame; f < testing::kEndRealFrame; ++f) {
    ++frames;
    VehicleState state;
    state.v = Vec3(u(rng), u(rng), 1.0 + u(rng));
    for (Run& run : runs) {
      if (run.policy == InvalidDepthPolicy::kOccupied && f % 5 != 0) continue;  // 10 frames suffice
      DepthPolicy policy;
      policy.invalid = run.policy;
      auto depth = testing::LoadRealDepth(f, policy);
      ASSERT_TRUE(depth.ok()) << depth.status().message();
      PyramidSet set(depth.value(), cam, Config(r, 1.0));
      auto mesh = kernels::DepthMesh::Build(depth.value(), cam, {});
      ASSERT_TRUE(mesh.ok());
      CandidateSampler sampler(cam, state, SamplingRange{1.0, 2.5, 1.0, 4.0, 4.0}, 1000 + f);
      for (int i = 0; i < 60; ++i) {
        const Trajectory traj = sampler.Build(sampler.Next());
        const bool p = set.Check(traj).free;
        const kernels::TrajectoryCheck e = mesh.value()->CheckTrajectory(
            traj, r, r / 4, p ? kernels::CheckMode::kFull : kernels::CheckMode::kVerdict);
        if (p) {
          run.max_violation = std::max(run.max_violation, e.max_violation_m);
          (e.free_within_tolerance() ? run.both_free : run.false_accept) += 1;
        } else {
          (e.free ? run.conservative : run.both_collide) += 1;
        }
      }
    }
  }
  EXPECT_EQ(frames, 50);
  for (const Run& run : runs) {
    std::printf("real frames (%s, r = %.2f m): both free %ld, false accept %ld, conservative reject %ld, both "
                "collide %ld; conservativeness %s; largest violation %.4f m\n",
                ToString(run.policy), r, run.both_free, run.false_accept, run.conservative, run.both_collide,
                run.both_free + run.conservative > 0
                    ? std::to_string(double(run.both_free) / double(run.both_free + run.conservative)).c_str()
                    : "n/a (nothing is free)",
                run.max_violation);
    EXPECT_EQ(run.false_accept, 0) << ToString(run.policy);
  }
  EXPECT_GT(runs[0].both_free, 0);
}

}  // namespace
}  // namespace paplan::core
