#include "sim/vio.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>

#include "paplan/core/flatness.h"
#include "paplan/kernels/perception_reference.h"

namespace paplan::sim {

namespace {

Mat3 Exp(const Vec3& w) {
  const double a = w.norm();
  if (a < 1e-15) return Mat3::Identity() + core::Skew(w);
  return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

double Angle(const Vec3& a, const Vec3& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); }

// ∂π(P')/∂P' for the pinhole model, 2×3.
Eigen::Matrix<double, 2, 3> ProjectionJacobian(const core::Camera& cam, const Vec3& P) {
  const double iz = 1.0 / P.z();
  Eigen::Matrix<double, 2, 3> J;
  J << cam.fx * iz, 0.0, -cam.fx * P.x() * iz * iz, 0.0, cam.fy * iz, -cam.fy * P.y() * iz * iz;
  return J;
}

Vec3 Log(const Mat3& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

struct BodyPose {
  Mat3 R_WB;
  Vec3 p_WB;
};

// Camera-frame point of landmark X seen from the body pose.
Vec3 InCamera(const core::Camera& cam, const BodyPose& b, const Vec3& X) {
  const Mat3 R_CW = (b.R_WB * cam.R_BC).transpose();
  return R_CW * (X - b.p_WB - b.R_WB * cam.t_BC);
}

// Normal equations of the PnP problem over the inliers at pose b; returns the count used.
// With P' = R_CW (X − p − R_WB t_BC): ∂P'/∂δp = −R_CW and ∂P'/∂δθ = R_CW S(X − p).
int Accumulate(const core::Camera& cam, const std::vector<Vec3>& X, const std::vector<Vec2>& uv,
               const std::vector<Eigen::Matrix2d>& W, const std::vector<char>& inlier, const BodyPose& b, Mat6* H,
               Vec6* g) {
  H->setZero();
  g->setZero();
  const Mat3 R_CW = (b.R_WB * cam.R_BC).transpose();
  int n = 0;
  for (std::size_t k = 0; k < X.size(); ++k) {
    if (!inlier[k]) continue;
    const Vec3 P = InCamera(cam, b, X[k]);
    if (!(P.z() > 1e-3)) continue;
    const Eigen::Matrix<double, 2, 3> Jp = ProjectionJacobian(cam, P);
    Eigen::Matrix<double, 2, 6> J;
    J.leftCols<3>() = -Jp * R_CW;
    J.rightCols<3>() = Jp * R_CW * core::Skew(X[k] - b.p_WB);
    const Vec2 r = uv[k] - cam.Project(P);
    *H += J.transpose() * W[k] * J;
    *g += J.transpose() * W[k] * r;
    ++n;
  }
  return n;
}

}  // namespace

ImuMeasurement SimulateImu(const core::FlatState& prev, const core::FlatState& now, const ImuNoise& n, Rng& rng) {
  ImuMeasurement m;
  m.delta_R = prev.R_WB.transpose() * now.R_WB * Exp(n.rotation_rad * Normal3(rng));
  m.delta_p = prev.R_WB.transpose() * (now.position - prev.position) + n.translation_m * Normal3(rng);
  m.velocity_B = now.R_WB.transpose() * now.velocity + n.velocity_m_s * Normal3(rng);
  m.acceleration_B = now.R_WB.transpose() * now.acceleration + n.acceleration_m_s2 * Normal3(rng);
  m.omega_B = now.omega + n.omega_rad_s * Normal3(rng);
  return m;
}

PnpResult SolvePnp(const core::Camera& cam, const std::vector<Vec3>& X, const std::vector<Vec2>& uv,
                   const std::vector<Eigen::Matrix2d>& W, const PosePrior& start, const PnpOptions& o) {
  PnpResult res;
  BodyPose b{start.R_WB, start.p_WB};
  res.inlier.assign(X.size(), 1);
  if (static_cast<int>(X.size()) < o.min_points) return res;
  // e of the current pose relative to the prior's mean, for the prior's gradient.
  auto prior_error = [&](const BodyPose& q) {
    Vec6 e;
    e.head<3>() = q.p_WB - start.p_WB;
    e.tail<3>() = Log(q.R_WB * start.R_WB.transpose());
    return e;
  };
  Mat6 H;
  Vec6 g;
  for (int round = 0; round <= o.rejection_rounds; ++round) {
    for (int it = 0; it < o.iterations; ++it) {
      if (Accumulate(cam, X, uv, W, res.inlier, b, &H, &g) < o.min_points) return res;
      H += start.information;
      g -= start.information * prior_error(b);
      const Eigen::LDLT<Mat6> ldlt(H);
      if (ldlt.info() != Eigen::Success) return res;
      const Vec6 delta = ldlt.solve(g);
      if (!delta.allFinite()) return res;
      b.p_WB += delta.head<3>();
      b.R_WB = Exp(delta.tail<3>()) * b.R_WB;
      ++res.iterations;
      if (delta.norm() < 1e-10) break;
    }
    // Reject the observations that the converged pose does not explain.
    bool changed = false;
    for (std::size_t k = 0; k < X.size(); ++k) {
      const Vec3 P = InCamera(cam, b, X[k]);
      const Vec2 r = uv[k] - cam.Project(P);
      const bool in = P.z() > 1e-3 && r.dot(W[k] * r) <= o.outlier_chi2;
      changed = changed || (in != static_cast<bool>(res.inlier[k]));
      res.inlier[k] = in ? 1 : 0;
    }
    if (!changed) break;
  }
  res.R_WB = b.R_WB;
  res.p_WB = b.p_WB;
  res.inliers = Accumulate(cam, X, uv, W, res.inlier, b, &H, &g);
  if (res.inliers < o.min_points) return res;
  const Eigen::LLT<Mat6> llt(H + start.information);
  if (llt.info() != Eigen::Success) return res;
  res.covariance = llt.solve(Mat6::Identity());
  res.ok = res.covariance.allFinite();
  return res;
}

bool FeatureCovariance(const core::Camera& cam, const Mat3& R_WB, const Vec3& p_WB, const std::vector<Vec3>& X,
                       const std::vector<Eigen::Matrix2d>& W, const std::vector<char>& inlier, Mat6* cov) {
  const BodyPose b{R_WB, p_WB};
  Mat6 info = Mat6::Zero();
  for (std::size_t k = 0; k < X.size(); ++k) {
    if (!inlier[k]) continue;
    const Vec3 P = InCamera(cam, b, X[k]);
    if (!(P.z() > 1e-3)) continue;
    const kernels::Mat26 J = kernels::FeatureJacobian(cam, P);
    info += J.transpose() * W[k] * J;
  }
  const Eigen::LLT<Mat6> llt(info);
  if (llt.info() != Eigen::Success) return false;
  *cov = llt.solve(Mat6::Identity());
  return cov->allFinite() && (cov->diagonal().array() > 0.0).all();
}

Triangulation TriangulatePoint(const core::Camera& cam, const std::vector<TriangulationView>& views, int iterations) {
  Triangulation out;
  const Vec3 bx = Vec3::UnitX();
  // The point nearest to all rays: Σ (I − d dᵀ)(X − c) = 0.
  Mat3 A = Mat3::Zero();
  Vec3 rhs = Vec3::Zero();
  int rays = 0;
  auto add_ray = [&](const Mat3& R_CW, const Vec3& t_CW, const Vec2& uv) {
    const Vec3 c = -R_CW.transpose() * t_CW;
    const Vec3 d = (R_CW.transpose() * cam.Deproject(uv.x(), uv.y(), 1.0)).normalized();
    const Mat3 P = Mat3::Identity() - d * d.transpose();
    A += P;
    rhs += P * c;
    ++rays;
  };
  for (const TriangulationView& v : views) {
    add_ray(v.R_CW, v.t_CW, v.uv);
    if (v.has_right) add_ray(v.R_CW, v.t_CW - v.stereo_baseline_m * bx, v.uv_right);
  }
  if (rays < 2) return out;
  const Eigen::FullPivLU<Mat3> lu(A);
  if (lu.rank() < 3) return out;
  Vec3 x = lu.solve(rhs);

  // Weighted Gauss-Newton; a stereo view is one 4-vector residual with correlated noise.
  Mat3 H = Mat3::Zero();
  auto normal_equations = [&](const Vec3& X, Mat3* Hm, Vec3* g, double* max_residual) {
    Hm->setZero();
    g->setZero();
    *max_residual = 0.0;
    for (const TriangulationView& v : views) {
      const Vec3 P = v.R_CW * X + v.t_CW;
      if (!(P.z() > cam.z_min)) return false;
      if (!v.has_right) {
        const Eigen::Matrix<double, 2, 3> J = ProjectionJacobian(cam, P) * v.R_CW;
        const Vec2 r = v.uv - cam.Project(P);
        const Eigen::Matrix2d Wv = v.cov.inverse();
        *Hm += J.transpose() * Wv * J;
        *g += J.transpose() * Wv * r;
        *max_residual = std::max(*max_residual, r.norm());
        continue;
      }
      const Vec3 PR = P - v.stereo_baseline_m * bx;
      if (!(PR.z() > cam.z_min)) return false;
      Eigen::Matrix<double, 4, 3> J;
      J.topRows<2>() = ProjectionJacobian(cam, P) * v.R_CW;
      J.bottomRows<2>() = ProjectionJacobian(cam, PR) * v.R_CW;
      Eigen::Vector4d r;
      r.head<2>() = v.uv - cam.Project(P);
      r.tail<2>() = v.uv_right - cam.Project(PR);
      Eigen::Matrix4d C;
      C << v.cov, v.cov, v.cov, v.cov + v.stereo_sigma_px * v.stereo_sigma_px * Eigen::Matrix2d::Identity();
      const Eigen::Matrix4d Wv = C.inverse();
      *Hm += J.transpose() * Wv * J;
      *g += J.transpose() * Wv * r;
      *max_residual = std::max({*max_residual, r.head<2>().norm(), r.tail<2>().norm()});
    }
    return true;
  };
  Vec3 g;
  double max_residual = 0.0;
  for (int it = 0; it < iterations; ++it) {
    if (!normal_equations(x, &H, &g, &max_residual)) return out;
    const Eigen::LDLT<Mat3> ldlt(H);
    if (ldlt.info() != Eigen::Success) return out;
    const Vec3 step = ldlt.solve(g);
    if (!step.allFinite()) return out;
    x += step;
    if (step.norm() < 1e-9 * (1.0 + x.norm())) break;
  }
  if (!normal_equations(x, &H, &g, &max_residual)) return out;
  const Eigen::LLT<Mat3> llt(H);
  if (llt.info() != Eigen::Success) return out;
  out.covariance = llt.solve(Mat3::Identity());
  if (!out.covariance.allFinite()) return out;
  const Vec3 ray = x + views.back().R_CW.transpose() * views.back().t_CW;  // X − c of the last view
  out.depth_std_ratio = std::sqrt(ray.normalized().dot(out.covariance * ray.normalized())) / ray.norm();
  out.max_residual_px = max_residual;
  out.X = x;
  out.ok = true;
  return out;
}

const char* ToString(VioStatus s) {
  switch (s) {
    case VioStatus::kTracking: return "tracking";
    case VioStatus::kLost: return "lost";
    case VioStatus::kFailed: return "failed";
  }
  return "?";
}

Status VioOptions::Validate() const {
  if (min_tracked < 3) return Status::InvalidArgument("vio.min_tracked: must be >= 3");
  if (max_lost_frames < 0) return Status::InvalidArgument("vio.max_lost_frames: must be >= 0");
  if (!(max_depth_std_ratio > 0.0)) return Status::InvalidArgument("vio.max_depth_std_ratio: must be > 0");
  if (!(retriangulate_factor > 1.0)) return Status::InvalidArgument("vio.retriangulate_factor: must be > 1");
  if (max_views < 2) return Status::InvalidArgument("vio.max_views: must be >= 2");
  if (forget_after_frames < 0) return Status::InvalidArgument("vio.forget_after_frames: must be >= 0");
  if (!(max_reprojection_px > 0.0)) return Status::InvalidArgument("vio.max_reprojection_px: must be > 0");
  if (!(stereo_baseline_m >= 0.0)) return Status::InvalidArgument("vio.stereo_baseline_m: must be >= 0");
  if (!(stereo_sigma_px > 0.0)) return Status::InvalidArgument("vio.stereo_sigma_px: must be > 0");
  return Status::Ok();
}

Vio::Vio(const VioOptions& options, const core::Camera& camera) : options_(options), camera_(camera) {}

void Vio::Initialize(const Mat3& R_WB, const Vec3& p_WB) {
  tracks_.clear();
  R_WB_ = R_WB;
  p_WB_ = p_WB;
  P_ = Mat6::Zero();
  frame_ = 0;
  lost_frames_ = 0;
  failed_ = false;
  first_frame_ = true;
  last_ = VioEstimate();
  last_.R_WB = R_WB;
  last_.p_WB = p_WB;
  last_.yaw = core::YawOfAttitude(R_WB);
}

std::vector<Vec3> Vio::Landmarks() const {
  std::vector<Vec3> out;
  for (const auto& [id, t] : tracks_)
    if (t.mapped) out.push_back(t.X);
  return out;
}

std::map<int, Vec3> Vio::MapById() const {
  std::map<int, Vec3> out;
  for (const auto& [id, t] : tracks_)
    if (t.mapped) out.emplace(id, t.X);
  return out;
}

bool Vio::Triangulate(const Track& track, Triangulation* t) const {
  *t = TriangulatePoint(camera_, track.views);
  return t->ok && t->max_residual_px <= options_.max_reprojection_px &&
         t->depth_std_ratio <= options_.max_depth_std_ratio;
}

void Vio::UpdateTrack(Track* track, const FeatureObservation& obs, const Mat3& R_CW, const Vec3& t_CW,
                      const Eigen::Matrix2d& cov) {
  TriangulationView v;
  v.R_CW = R_CW;
  v.t_CW = t_CW;
  v.uv = obs.uv;
  v.cov = cov;
  v.has_right = obs.has_right && options_.stereo_baseline_m > 0.0;
  v.uv_right = obs.uv_right;
  v.stereo_baseline_m = options_.stereo_baseline_m;
  v.stereo_sigma_px = options_.stereo_sigma_px;
  track->views.push_back(v);
  if (static_cast<int>(track->views.size()) > options_.max_views) track->views.erase(track->views.begin() + 1);
  track->last_seen = frame_;
  if (!known_map_.empty()) {
    // The oracle map: the landmark where it truly is, with no uncertainty.
    if (!track->mapped && obs.id >= 0 && obs.id < static_cast<int>(known_map_.size())) {
      track->mapped = true;
      track->X = known_map_[static_cast<std::size_t>(obs.id)];
      track->covariance = Mat3::Zero();
    }
    return;
  }
  Triangulation tri;
  if (!track->mapped) {
    if (!Triangulate(*track, &tri)) return;
    track->mapped = true;
    track->X = tri.X;
    track->covariance = tri.covariance;
  }
  // The angle that the first and the newest camera centres subtend at the point. (The angle
  // between two measured rays would not do: pixel noise alone tilts the rays of a camera at
  // rest by about σ_n/f.)
  const auto centre = [](const TriangulationView& w) { return Vec3(-w.R_CW.transpose() * w.t_CW); };
  track->parallax =
      std::max(track->parallax, Angle(centre(track->views.front()) - track->X, centre(v) - track->X));
  if (track->parallax_at_triangulation == 0.0) {
    track->parallax_at_triangulation = std::max(track->parallax, 1e-6);
    return;
  }
  if (track->parallax >= options_.retriangulate_factor * track->parallax_at_triangulation &&
      track->parallax_at_triangulation < options_.retriangulate_max_parallax_rad && Triangulate(*track, &tri)) {
    track->X = tri.X;
    track->covariance = tri.covariance;
    track->parallax_at_triangulation = track->parallax;
  }
}

VioEstimate Vio::Process(const FeatureFrame& frame, const ImuMeasurement& imu) {
  ++frame_;
  VioEstimate est;
  est.t = frame.t;
  est.observed = static_cast<int>(frame.observations.size());
  est.omega_B = imu.omega_B;

  // 1. Prediction from the previous estimate (the first frame sits at the known start).
  Mat3 R_WB = R_WB_;
  Vec3 p_WB = p_WB_;
  Mat6 P_pred = P_;
  if (!first_frame_) {
    R_WB = R_WB_ * imu.delta_R;
    p_WB = p_WB_ + R_WB_ * imu.delta_p;
    const ImuNoise& q = options_.imu;
    P_pred.diagonal().head<3>().array() += q.translation_m * q.translation_m;
    P_pred.diagonal().tail<3>().array() += q.rotation_rad * q.rotation_rad;
  }

  // 2. The noise the estimator expects on each observation (blur from its own motion), and the
  //    weights of the matched ones, which add the landmark's uncertainty.
  kernels::PoseSample motion;
  motion.R_WB = R_WB;
  motion.t_WB = p_WB;
  motion.v_W = R_WB * imu.velocity_B;
  motion.omega_B = imu.omega_B;
  const Mat3 R_CW_pred = (R_WB * camera_.R_BC).transpose();
  std::vector<Eigen::Matrix2d> expected(frame.observations.size(),
                                        camera_.sigma_px * camera_.sigma_px * Eigen::Matrix2d::Identity());
  std::vector<Vec3> X;
  std::vector<Vec2> uv;
  std::vector<Eigen::Matrix2d> W, W_obs;
  for (std::size_t i = 0; i < frame.observations.size(); ++i) {
    const FeatureObservation& o = frame.observations[i];
    const auto it = tracks_.find(o.id);
    const bool mapped = it != tracks_.end() && it->second.mapped;
    // Where the landmark should be: the map's point, or the ray at a nominal depth for the
    // blur of a new feature.
    const Vec3 P = mapped ? kernels::FeatureInCamera(motion, camera_, it->second.X)
                          : camera_.Deproject(o.uv.x(), o.uv.y(), 3.0);
    if (P.z() > 1e-3) {
      const Vec2 bdot = kernels::ImageVelocity(camera_, P, kernels::FeatureCameraVelocity(motion, camera_, P));
      expected[i] = kernels::BlurCovariance(bdot, camera_.exposure_s, camera_.sigma_px);
    }
    if (!mapped || !(P.z() > 1e-3)) continue;
    const Eigen::Matrix<double, 2, 3> J_X = ProjectionJacobian(camera_, P) * R_CW_pred;
    X.push_back(it->second.X);
    uv.push_back(o.uv);
    W.push_back((expected[i] + J_X * it->second.covariance * J_X.transpose()).inverse());
    W_obs.push_back(expected[i].inverse());
  }
  est.matched = static_cast<int>(X.size());

  // 3. The update.
  if (failed_) {
    est.status = VioStatus::kFailed;
  } else if (first_frame_) {
    est.status = VioStatus::kTracking;
  } else if (restart_) {
    // Re-initialisation (Restart): the predicted pose is taken as known, a new map starts here.
    est.status = VioStatus::kTracking;
    P_pred = Mat6::Zero();
    lost_frames_ = 0;
  } else {
    PnpOptions pnp = options_.pnp;
    pnp.min_points = options_.min_tracked;
    const PosePrior prior{R_WB, p_WB, P_pred.inverse()};
    const PnpResult r = SolvePnp(camera_, X, uv, W, prior, pnp);
    est.tracked = r.inliers;
    if (r.ok) {
      est.status = VioStatus::kTracking;
      R_WB = r.R_WB;
      p_WB = r.p_WB;
      P_pred = r.covariance;
      Mat6 cov;
      est.has_pos_std = FeatureCovariance(camera_, R_WB, p_WB, X, W_obs, r.inlier, &cov);
      if (est.has_pos_std) est.pos_std = cov.diagonal().head<3>().cwiseSqrt();
      lost_frames_ = 0;
    } else {
      est.status = VioStatus::kLost;
      if (++lost_frames_ > options_.max_lost_frames) {
        failed_ = true;
        est.status = VioStatus::kFailed;
      }
    }
  }
  first_frame_ = false;
  restart_ = false;
  R_WB_ = R_WB;
  p_WB_ = p_WB;
  P_ = P_pred;

  // 4.–5. Tracks and map, from the estimated pose of this frame.
  if (!failed_) {
    const Mat3 R_CW = (R_WB * camera_.R_BC).transpose();
    const Vec3 t_CW = -R_CW * (p_WB + R_WB * camera_.t_BC);
    for (std::size_t i = 0; i < frame.observations.size(); ++i)
      UpdateTrack(&tracks_[frame.observations[i].id], frame.observations[i], R_CW, t_CW, expected[i]);
    for (auto it = tracks_.begin(); it != tracks_.end();) {
      if (frame_ - it->second.last_seen > options_.forget_after_frames) it = tracks_.erase(it);
      else ++it;
    }
  }
  int mapped = 0;
  for (const auto& [id, t] : tracks_) mapped += t.mapped ? 1 : 0;
  est.map_size = mapped;

  return Publish(std::move(est), imu);  // (R_WB_, p_WB_ are this frame's R_WB, p_WB)
}

void Vio::Shift(const Vec3& dp_W, double yaw_rad) {
  const Mat3 Rz = Eigen::AngleAxisd(yaw_rad, Vec3::UnitZ()).toRotationMatrix();
  const Vec3 c = p_WB_;  // the pivot: the current estimated position
  auto point = [&](const Vec3& X) { return Vec3(Rz * (X - c) + c + dp_W); };
  for (auto& [id, t] : tracks_) {
    t.X = point(t.X);
    t.covariance = Rz * t.covariance * Rz.transpose();
    // A view's camera, world → camera: X_C = R_CW X + t_CW with X = Rzᵀ (X' − c − dp) + c.
    for (TriangulationView& v : t.views) {
      const Mat3 R_CW = v.R_CW * Rz.transpose();
      v.t_CW = v.t_CW + v.R_CW * c - R_CW * (c + dp_W);
      v.R_CW = R_CW;
    }
  }
  for (Vec3& X : known_map_) X = point(X);
  Mat6 rot = Mat6::Zero();
  rot.topLeftCorner<3, 3>() = Rz;
  rot.bottomRightCorner<3, 3>() = Rz;
  P_ = rot * P_ * rot.transpose();
  p_WB_ = c + dp_W;
  R_WB_ = Rz * R_WB_;
  last_.p_WB = p_WB_;
  last_.R_WB = R_WB_;
  last_.yaw = core::YawOfAttitude(R_WB_);
  last_.v_W = Rz * last_.v_W;
  last_.a_W = Rz * last_.a_W;
  last_.covariance = P_;
}

VioEstimate Vio::DeadReckon(const FeatureFrame& frame, const ImuMeasurement& imu) {
  ++frame_;
  tracks_.clear();
  VioEstimate est;
  est.t = frame.t;
  est.status = failed_ ? VioStatus::kFailed : VioStatus::kLost;
  est.observed = static_cast<int>(frame.observations.size());
  est.omega_B = imu.omega_B;
  if (!first_frame_) {
    p_WB_ = p_WB_ + R_WB_ * imu.delta_p;  // with the previous attitude, as Process predicts
    R_WB_ = R_WB_ * imu.delta_R;
    const ImuNoise& q = options_.imu;
    P_.diagonal().head<3>().array() += q.translation_m * q.translation_m;
    P_.diagonal().tail<3>().array() += q.rotation_rad * q.rotation_rad;
  }
  first_frame_ = false;
  return Publish(std::move(est), imu);
}

VioEstimate Vio::Publish(VioEstimate est, const ImuMeasurement& imu) {
  est.R_WB = R_WB_;
  est.p_WB = p_WB_;
  est.covariance = P_;
  est.yaw = core::YawOfAttitude(R_WB_);
  est.v_W = R_WB_ * imu.velocity_B;
  est.a_W = R_WB_ * imu.acceleration_B;
  last_ = est;
  return est;
}

void Vio::Restart() {
  tracks_.clear();
  lost_frames_ = 0;
  restart_ = true;
}

}  // namespace paplan::sim
