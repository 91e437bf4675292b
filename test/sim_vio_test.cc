// Tests of tools/sim/vio.cc: PnP against OpenCV and Monte Carlo, triangulation, and the
// estimator in flight (drift, failure).
#include "sim/vio.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "paplan/core/flatness.h"
#include "sim/worlds.h"

namespace paplan::sim {
namespace {

Mat3 RotZ(double a) { return Eigen::AngleAxisd(a, Vec3::UnitZ()).toRotationMatrix(); }

// Landmarks scattered 2–8 m in front of a body at p with yaw, and the camera's view of them.
struct Scene {
  core::Camera cam;
  Mat3 R_WB;
  Vec3 p_WB;
  std::vector<Vec3> X;
};
Scene RandomScene(Rng& rng, int n) {
  Scene s;
  s.R_WB = RotZ(0.4) * Eigen::AngleAxisd(0.05, Vec3::UnitX()).toRotationMatrix();
  s.p_WB = Vec3(1.0, -0.5, 1.2);
  const Mat3 R_WC = s.R_WB * s.cam.R_BC;
  while (static_cast<int>(s.X.size()) < n) {
    const double Z = Uniform(rng, 2.0, 8.0);
    const Vec3 P = s.cam.Deproject(Uniform(rng, 20.0, 620.0), Uniform(rng, 20.0, 460.0), Z);
    s.X.push_back(R_WC * P + s.p_WB);
  }
  return s;
}

Vec3 Log(const Mat3& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

TEST(SimVio, PnpAgreesWithOpenCvSolvePnp) {
  Rng rng(21);
  const Scene s = RandomScene(rng, 60);
  const kernels::PoseSample truth = [&] {
    kernels::PoseSample p;
    p.R_WB = s.R_WB;
    p.t_WB = s.p_WB;
    return p;
  }();
  std::vector<Vec2> uv;
  std::vector<Eigen::Matrix2d> W(s.X.size(), Eigen::Matrix2d::Identity());
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (const Vec3& X : s.X) {
    uv.push_back(s.cam.Project(kernels::FeatureInCamera(truth, s.cam, X)) + 1.5 * Normal2(rng));
    object.emplace_back(X.x(), X.y(), X.z());
    image.emplace_back(uv.back().x(), uv.back().y());
  }
  PosePrior start;
  start.R_WB = RotZ(0.03) * s.R_WB;
  start.p_WB = s.p_WB + Vec3(0.1, -0.05, 0.04);
  PnpOptions opt;
  opt.outlier_chi2 = 1e9;  // OpenCV does not reject: compare the plain least-squares optimum
  opt.iterations = 30;
  const PnpResult r = SolvePnp(s.cam, s.X, uv, W, start, opt);
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.inliers, 60);

  const Mat3 R_CW0 = (start.R_WB * s.cam.R_BC).transpose();
  const Vec3 t_CW0 = -R_CW0 * start.p_WB;
  cv::Mat R0(3, 3, CV_64F), rvec, tvec = (cv::Mat_<double>(3, 1) << t_CW0.x(), t_CW0.y(), t_CW0.z());
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R0.at<double>(i, j) = R_CW0(i, j);
  cv::Rodrigues(R0, rvec);
  const cv::Mat K = (cv::Mat_<double>(3, 3) << s.cam.fx, 0, s.cam.cx, 0, s.cam.fy, s.cam.cy, 0, 0, 1);
  ASSERT_TRUE(cv::solvePnP(object, image, K, cv::noArray(), rvec, tvec, true, cv::SOLVEPNP_ITERATIVE));
  cv::Mat Rcv;
  cv::Rodrigues(rvec, Rcv);
  Mat3 R_CW_cv;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R_CW_cv(i, j) = Rcv.at<double>(i, j);
  const Vec3 c_cv = -R_CW_cv.transpose() * Vec3(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  const Mat3 R_CW = (r.R_WB * s.cam.R_BC).transpose();
  EXPECT_LT((r.p_WB - c_cv).norm(), 1e-6) << "ours " << r.p_WB.transpose() << " OpenCV " << c_cv.transpose();
  EXPECT_LT(Log(R_CW * R_CW_cv.transpose()).norm(), 1e-6);
  EXPECT_GT((r.p_WB - s.p_WB).norm(), 1e-4) << "noise moved the optimum off the truth, as it should";
}

TEST(SimVio, PnpCovarianceMatchesMonteCarloWithAnisotropicNoise) {
  Rng rng(5);
  const Scene s = RandomScene(rng, 25);
  kernels::PoseSample truth;
  truth.R_WB = s.R_WB;
  truth.t_WB = s.p_WB;
  // Per-point anisotropic covariances, as blur makes them.
  std::vector<Eigen::Matrix2d> cov, W;
  for (std::size_t k = 0; k < s.X.size(); ++k) {
    const Vec2 bdot(Uniform(rng, -900.0, 900.0), Uniform(rng, -900.0, 900.0));
    cov.push_back(kernels::BlurCovariance(bdot, 0.01, 1.0));
    W.push_back(cov.back().inverse());
  }
  const int trials = 600;
  Mat6 sample = Mat6::Zero(), predicted = Mat6::Zero();
  for (int i = 0; i < trials; ++i) {
    std::vector<Vec2> uv;
    for (std::size_t k = 0; k < s.X.size(); ++k) {
      const Eigen::Matrix2d L = cov[k].llt().matrixL();
      uv.push_back(s.cam.Project(kernels::FeatureInCamera(truth, s.cam, s.X[k])) + L * Normal2(rng));
    }
    PosePrior start;
    start.R_WB = s.R_WB;
    start.p_WB = s.p_WB;
    PnpOptions opt;
    opt.outlier_chi2 = 1e9;
    const PnpResult r = SolvePnp(s.cam, s.X, uv, W, start, opt);
    ASSERT_TRUE(r.ok);
    Vec6 e;
    e.head<3>() = r.p_WB - s.p_WB;
    e.tail<3>() = Log(r.R_WB * s.R_WB.transpose());
    sample += e * e.transpose() / trials;
    predicted += r.covariance / trials;
  }
  for (int i = 0; i < 6; ++i)
    EXPECT_NEAR(sample(i, i) / predicted(i, i), 1.0, 0.2) << "axis " << i << ", seed 5, " << trials << " trials";
}

TEST(SimVio, FeatureCovarianceIsTheSpecPerceptionCovarianceAtThatPose) {
  Rng rng(9);
  const Scene s = RandomScene(rng, 40);
  kernels::PoseSample pose;
  pose.R_WB = s.R_WB;
  pose.t_WB = s.p_WB;
  std::vector<Eigen::Matrix2d> W(s.X.size(), Eigen::Matrix2d::Identity() / (s.cam.sigma_px * s.cam.sigma_px));
  Mat6 cov;
  ASSERT_TRUE(FeatureCovariance(s.cam, s.R_WB, s.p_WB, s.X, W, std::vector<char>(s.X.size(), 1), &cov));
  const kernels::SampleCost ref = kernels::EvaluatePose(pose, s.cam, s.X, 6);  // at rest: Σ_b = σ_n² I
  ASSERT_FALSE(ref.degenerate);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(std::sqrt(cov(i, i)), ref.pos_std[i], 1e-12 * ref.pos_std[i] + 1e-15);
}

TEST(SimVio, TriangulationIsExactWithoutNoiseAndItsDepthErrorMatchesMonteCarlo) {
  const core::Camera cam;
  const Vec3 X(0.4, -0.3, 6.0);  // camera frame of the first view = world
  // Two monocular views 0.5 m apart.
  std::vector<TriangulationView> views(2);
  views[1].t_CW = -Vec3(0.5, 0.0, 0.1);
  for (TriangulationView& v : views) v.uv = cam.Project(v.R_CW * X + v.t_CW);
  Triangulation t = TriangulatePoint(cam, views);
  ASSERT_TRUE(t.ok);
  EXPECT_LT((t.X - X).norm(), 1e-9);
  // One stereo view (the D455's 95 mm): depth from disparity alone.
  TriangulationView stereo;
  stereo.uv = cam.Project(X);
  stereo.has_right = true;
  stereo.stereo_baseline_m = 0.095;
  stereo.stereo_sigma_px = 0.3;
  stereo.cov = 9.0 * Eigen::Matrix2d::Identity();
  stereo.uv_right = cam.Project(X - Vec3(0.095, 0.0, 0.0));
  t = TriangulatePoint(cam, {stereo});
  ASSERT_TRUE(t.ok);
  EXPECT_LT((t.X - X).norm(), 1e-9);
  const double predicted = t.depth_std_ratio;
  Rng rng(17);
  double sum2 = 0.0;
  const int trials = 2000;
  for (int i = 0; i < trials; ++i) {
    TriangulationView v = stereo;
    const Vec2 common = 3.0 * Normal2(rng);
    v.uv += common;
    v.uv_right += common + 0.3 * Normal2(rng);
    const Triangulation r = TriangulatePoint(cam, {v});
    ASSERT_TRUE(r.ok);
    sum2 += std::pow((r.X.norm() - X.norm()) / X.norm(), 2);
  }
  // Textbook stereo: σ_Z/Z = Z σ_d / (f b) with σ_d the matching error.
  EXPECT_NEAR(predicted, X.z() * 0.3 / (cam.fx * 0.095), 0.1 * predicted);
  EXPECT_NEAR(std::sqrt(sum2 / trials), predicted, 0.15 * predicted) << "seed 17";
}

TEST(SimVio, SimulatedImuWithoutNoiseIsTheTrueRelativeMotion) {
  core::FlatState a, b;
  a.R_WB = RotZ(0.3);
  a.position = Vec3(1.0, 2.0, 1.0);
  b.R_WB = RotZ(0.5) * Eigen::AngleAxisd(0.1, Vec3::UnitY()).toRotationMatrix();
  b.position = Vec3(1.2, 2.1, 1.05);
  b.velocity = Vec3(1.0, 0.5, 0.0);
  b.omega = Vec3(0.1, 0.2, 0.3);
  Rng rng(1);
  ImuNoise none{0.0, 0.0, 0.0, 0.0, 0.0};
  const ImuMeasurement m = SimulateImu(a, b, none, rng);
  EXPECT_LT((a.R_WB * m.delta_R - b.R_WB).norm(), 1e-12);
  EXPECT_LT((a.position + a.R_WB * m.delta_p - b.position).norm(), 1e-12);
  EXPECT_LT((b.R_WB * m.velocity_B - b.velocity).norm(), 1e-12);
  EXPECT_EQ(m.omega_B, b.omega);
}

// Flies the VIO along a scripted true motion at 15 Hz and returns its estimates.
struct Flight {
  std::vector<VioEstimate> est;
  std::vector<core::FlatState> truth;
  std::vector<int> observed;
  std::map<int, Vec3> map;  // the VIO's map at the end
};
// known_map: Vio::SetKnownMap's points (empty: the VIO triangulates its map).
Flight Fly(const World& w, const FeatureSensorOptions& fo, const VioOptions& vo, double T,
           const std::function<core::FlatState(double)>& motion, std::uint64_t seed,
           const std::vector<Vec3>& known_map = {}) {
  Flight f;
  Vio vio(vo, fo.camera);
  Rng sensor(seed), imu(seed + 1);
  core::FlatState prev = motion(0.0);
  vio.Initialize(prev.R_WB, prev.position);
  vio.SetKnownMap(known_map);
  for (int k = 0; k * (1.0 / 15.0) <= T + 1e-9; ++k) {
    const double t = k / 15.0;
    const core::FlatState s = motion(t);
    const FeatureFrame ff = ObserveFeatures(w, fo, PoseSampleOf(s, t), sensor);
    f.est.push_back(vio.Process(ff, k == 0 ? ImuMeasurement() : SimulateImu(prev, s, vo.imu, imu)));
    f.truth.push_back(s);
    f.observed.push_back(static_cast<int>(ff.observations.size()));
    prev = s;
  }
  f.map = vio.MapById();
  return f;
}

std::function<core::FlatState(double)> StraightFlight(const World& w) {
  const core::Trajectory traj = core::Trajectory::MinJerk(w.start, Vec3::Zero(), Vec3::Zero(), w.goal, 5.0);
  return [traj, w](double t) {
    const core::YawProfile yaw(traj, w.goal, w.start_yaw);
    return core::EvaluateFlat(traj, yaw, std::min(t, traj.duration()));
  };
}

TEST(SimVio, ErrorStaysSmallWithManyFeaturesAndNoMotionBlur) {
  const World w = MakeWorld("plane").value();
  FeatureSensorOptions fo;
  fo.camera.exposure_s = 0.0;
  const Flight f = Fly(w, fo, VioOptions(), 5.0, StraightFlight(w), 3);
  double worst = 0.0;
  for (std::size_t k = 0; k < f.est.size(); ++k) {
    EXPECT_EQ(f.est[k].status, VioStatus::kTracking) << "frame " << k;
    EXPECT_GT(f.est[k].map_size, 100);
    const double e = (f.est[k].p_WB - f.truth[k].position).norm();
    ASSERT_TRUE(std::isfinite(e));
    worst = std::max(worst, e);
    if (k > 0) {
      EXPECT_TRUE(f.est[k].has_pos_std);
    }
  }
  std::printf("6 m over a textured plane: max position error %.4f m (seed 3)\n", worst);
  EXPECT_LT(worst, 0.05);
  EXPECT_GT(worst, 0.0) << "the estimate is not the truth";
}

// The oracle map (docs/simulator.md, "The VIO model"): every landmark is mapped exactly where it
// is, and the estimate, which no longer drifts through a map made from its own poses, stays closer
// to the truth than the VIO's own at 3 px of pixel noise (under half its mean squared error).
TEST(SimVio, WithTheTrueMapTheLandmarksAreExactAndTheEstimateDoesNotDriftThroughTheMap) {
  const World w = MakeWorld("plane").value();
  std::vector<Vec3> truth;
  for (const Landmark& l : w.landmarks()) truth.push_back(l.position);
  FeatureSensorOptions fo;  // SPEC §10's camera: σ_n 3 px, 8 ms
  double error[2] = {0.0, 0.0};
  for (std::uint64_t seed : {1, 2, 3}) {
    const Flight own = Fly(w, fo, VioOptions(), 5.0, StraightFlight(w), seed);
    const Flight oracle = Fly(w, fo, VioOptions(), 5.0, StraightFlight(w), seed, truth);
    ASSERT_GT(oracle.map.size(), 100u);
    for (const auto& [id, X] : oracle.map) EXPECT_EQ(X, truth[static_cast<std::size_t>(id)]) << id;
    int moved = 0;
    for (const auto& [id, X] : own.map) moved += X != truth[static_cast<std::size_t>(id)] ? 1 : 0;
    EXPECT_EQ(moved, static_cast<int>(own.map.size())) << "the VIO's own map is triangulated, not the truth";
    for (std::size_t k = 0; k < own.est.size(); ++k) EXPECT_EQ(oracle.est[k].status, VioStatus::kTracking) << k;
    for (std::size_t k = 0; k < own.est.size(); ++k) {
      error[0] += (own.est[k].p_WB - own.truth[k].position).squaredNorm() / own.est.size();
      error[1] += (oracle.est[k].p_WB - oracle.truth[k].position).squaredNorm() / own.est.size();
    }
  }
  std::printf("RMS error over 3 seeds: own map %.4f m, true map %.4f m\n", std::sqrt(error[0] / 3), std::sqrt(error[1] / 3));
  EXPECT_LT(error[1], 0.5 * error[0]);
  EXPECT_GT(error[1], 0.0) << "the pixel noise still moves the estimate";
}

TEST(SimVio, ErrorAndReportedStdGrowWithPixelNoise) {
  const World w = MakeWorld("plane").value();
  double error[2] = {0.0, 0.0}, std_sum[2] = {0.0, 0.0};
  const double sigma[2] = {1.0, 6.0};
  for (int i = 0; i < 2; ++i) {
    FeatureSensorOptions fo;
    fo.camera.exposure_s = 0.0;
    fo.camera.sigma_px = sigma[i];
    for (std::uint64_t seed : {1, 2, 3}) {
      const Flight f = Fly(w, fo, VioOptions(), 5.0, StraightFlight(w), seed);
      for (std::size_t k = 1; k < f.est.size(); ++k) {
        error[i] += (f.est[k].p_WB - f.truth[k].position).norm();
        std_sum[i] += f.est[k].PosStdMean();
      }
    }
  }
  EXPECT_GT(error[1], 2.0 * error[0]) << "mean error " << error[0] << " vs " << error[1] << " (summed)";
  // pos_std is σ_n times a function of the geometry: about 6 times larger.
  EXPECT_NEAR(std_sum[1] / std_sum[0], 6.0, 1.2);
}

TEST(SimVio, FailsAndSaysSoWhenTheFeaturesVanish) {
  const World w = MakeWorld("blank_wall").value();
  // Hover facing the textured wall for 1 s, then turn round to the blank wall in 1 s.
  auto motion = [&](double t) {
    const double s = std::clamp(t - 1.0, 0.0, 1.0);
    const double yaw = M_PI * (1.0 - (10 * s * s * s - 15 * s * s * s * s + 6 * s * s * s * s * s));
    const double rate = -M_PI * (30 * s * s - 60 * s * s * s + 30 * s * s * s * s) * (t > 1.0 && t < 2.0 ? 1.0 : 0.0);
    core::FlatState st;
    st.position = w.start;
    st.velocity = st.acceleration = st.jerk = Vec3::Zero();
    st.yaw = yaw;
    st.yaw_rate = rate;
    core::AttitudeAndRates(st.acceleration, st.jerk, yaw, rate, &st.R_WB, &st.omega, &st.thrust);
    return st;
  };
  FeatureSensorOptions fo;
  const VioOptions vo;
  const Flight f = Fly(w, fo, vo, 3.0, motion, 7);
  int first_blind = -1, first_failed = -1;
  for (std::size_t k = 0; k < f.est.size(); ++k) {
    const int k_int = static_cast<int>(k);
    if (k < 15) {
      EXPECT_EQ(f.est[k].status, VioStatus::kTracking) << "frame " << k << ": facing the texture";
    }
    if (first_blind < 0 && f.observed[k] < vo.min_tracked) first_blind = k_int;
    if (first_failed < 0 && f.est[k].status == VioStatus::kFailed) first_failed = k_int;
    if (first_failed >= 0) {
      EXPECT_EQ(f.est[k].status, VioStatus::kFailed) << "failure is final (frame " << k << ")";
    }
  }
  ASSERT_GE(first_blind, 0) << "the turn must lose the features";
  ASSERT_GE(first_failed, 0) << "the VIO must report its failure";
  EXPECT_LE(first_failed, first_blind + vo.max_lost_frames + 1);
  EXPECT_GE(first_failed, first_blind);
}

}  // namespace
}  // namespace paplan::sim
