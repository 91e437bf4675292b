#include "paplan/core/frame.h"

#include <Eigen/SVD>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>

#include "paplan/core/flatness.h"
#include "paplan/core/json_reader.h"
#include "paplan/core/limits.h"

namespace paplan::core {

namespace {

// Prefixes a message from a library call (which names its own field) unless it already starts
// with the field's name, or names the camera field the image disagrees with.
Status Named(const Status& s, const std::string& field) {
  if (s.ok() || s.message().rfind(field, 0) == 0 || s.message().rfind("camera.", 0) == 0) return s;
  return Status(s.code(), field + ": " + s.message());
}

// The attitude as state.q_WB ([w, x, y, z], normalised) or state.R_WB. Estimators and datasets
// write rotations to a few digits (the kitchen poses of test/data are orthonormal to ~1.5e-4),
// so an R_WB within kRotationTolerance of a rotation is projected onto the nearest one
// (R = U Vᵀ of its SVD), with one note on stderr per process; beyond that it is an error.
Mat3 ReadAttitude(const JsonObject& o) {
  constexpr double kExact = 1e-6, kRotationTolerance = 1e-3;
  if (o.Has("R_WB") && o.Has("q_WB")) o.Fail("q_WB", "give either R_WB or q_WB, not both");
  if (o.Has("q_WB")) {
    const nlohmann::json& a = o.Array("q_WB");
    if (a.size() != 4) o.Fail("q_WB", "expected [w, x, y, z], got " + std::to_string(a.size()) + " numbers");
    const std::string field = o.Field("q_WB");
    Eigen::Quaterniond q(NumberAt(a[0], field + "[0]"), NumberAt(a[1], field + "[1]"), NumberAt(a[2], field + "[2]"),
                         NumberAt(a[3], field + "[3]"));
    if (!(q.norm() > 1e-6)) o.Fail("q_WB", "must be a non-zero quaternion");
    return q.normalized().toRotationMatrix();
  }
  const Mat3 R = o.Matrix3("R_WB", Mat3::Identity());
  if ((R.transpose() * R - Mat3::Identity()).isZero(kExact) && std::fabs(R.determinant() - 1.0) <= kExact) return R;
  double off = 0.0;
  const Mat3 nearest = NearestRotation(R, &off);
  if (nearest.determinant() < 0.0 || off > kRotationTolerance)
    o.Fail("R_WB", "must be a rotation matrix (orthonormal to 1e-3, det +1)");
  static std::once_flag noted;
  std::call_once(noted, [&] {
    std::fprintf(stderr, "paplan: note: %s is orthonormal only to %.1e; using the nearest rotation\n",
                 o.Field("R_WB").c_str(), off);
  });
  return nearest;
}

VehicleState ReadState(const JsonObject& o, double* yaw) {
  o.RejectUnknown({"p", "v", "a", "R_WB", "q_WB", "yaw"});
  VehicleState st;
  st.p = o.Vector3("p", limits::kMaxPosition);
  st.v = o.Vector3("v", limits::kMaxVelocity);
  st.a = o.Vector3("a", limits::kMaxAcceleration);
  if (o.Has("R_WB") || o.Has("q_WB")) {
    st.R_WB = ReadAttitude(o);
    *yaw = o.Has("yaw") ? o.Number("yaw", 0.0, -limits::kMaxYaw, limits::kMaxYaw)
                        : YawOfAttitude(st.R_WB);  // SPEC §3's ψ, as the planner and the simulator use it
  } else {
    if (!o.Has("yaw")) o.Fail("R_WB", "missing: give state.R_WB, or state.yaw to derive it from state.a");
    *yaw = o.Number("yaw", 0.0, -limits::kMaxYaw, limits::kMaxYaw);
    if (!((st.a + Vec3(0.0, 0.0, kGravity)).norm() > 1e-6))
      o.Fail("a", "the thrust a + g e_z is zero, so the attitude is undefined: give state.R_WB");
    st.R_WB = AttitudeFromAcceleration(st.a, *yaw);
  }
  return st;
}

}  // namespace

Mat3 NearestRotation(const Mat3& R, double* off) {
  const Eigen::JacobiSVD<Mat3> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  if (off) *off = (svd.singularValues() - Vec3::Ones()).cwiseAbs().maxCoeff();
  return svd.matrixU() * svd.matrixV().transpose();
}

Expected<VehicleState> ParseState(const nlohmann::json& j, const std::string& path, double* yaw) {
  try {
    return ReadState(JsonObject(j, path), yaw);
  } catch (const FieldError& e) {
    return Status::InvalidArgument(e.what());
  }
}

Expected<Frame> ParseFrame(const nlohmann::json& j, const std::string& base_dir) {
  Frame f;
  std::string depth_path;
  double scale_m = 1e-3;
  try {
    const JsonObject o(j, "");
    o.RejectUnknown({"depth", "camera", "vio_camera", "state", "vio", "goal", "features", "planner"});
    if (o.Has("planner")) {
      auto planner = ParsePlannerConfig(o.Raw("planner"), "planner");
      if (!planner.ok()) return planner.status();
      f.planner = std::move(planner).value();
    }
    auto camera = ParseCamera(o.Raw("camera"), "camera");
    if (!camera.ok()) return camera.status();
    f.camera = std::move(camera).value();
    if (o.Has("vio_camera")) {
      auto vio = ParseCamera(o.Raw("vio_camera"), "vio_camera");
      if (!vio.ok()) return vio.status();
      f.vio_camera = std::move(vio).value();
    }
    f.state = ReadState(o.Object("state"), &f.yaw);
    if (o.Has("vio")) {
      const JsonObject v = o.Object("vio");
      v.RejectUnknown({"lost", "position_std"});
      f.vio_lost = v.Bool("lost", false);
      if (v.Has("position_std")) f.position_std_m = v.Number("position_std", 0.0, 0.0, limits::kMaxPosition);
    }
    f.goal = o.Vector3("goal", limits::kMaxPosition);
    auto features = ParseFeatures(o.Raw("features"), "features");
    if (!features.ok()) return features.status();
    f.features = std::move(features).value();
    const JsonObject d = o.Object("depth");
    d.RejectUnknown({"path", "scale_m"});
    if (!d.Has("path")) d.Fail("path", "missing required field");
    depth_path = d.String("path", "");
    if (depth_path.empty()) d.Fail("path", "must not be empty");
    scale_m = d.PositiveNumber("scale_m", scale_m);
  } catch (const FieldError& e) {
    return Status::InvalidArgument(e.what());
  } catch (const nlohmann::json::exception& e) {
    return Status::InvalidArgument(e.what());
  }

  std::filesystem::path p(depth_path);
  if (p.is_relative() && !base_dir.empty()) p = std::filesystem::path(base_dir) / p;
  // The camera's size is checked against the file's header before the image is decoded.
  auto depth = DepthImage::Load(p.string(), scale_m, f.planner.depth, f.camera.width, f.camera.height);
  if (!depth.ok()) return Named(depth.status(), "depth");
  f.depth = std::move(depth).value();
  if (f.depth.width() != f.camera.width)
    return Status::InvalidArgument("camera.width: " + std::to_string(f.camera.width) +
                                   " does not match the depth image width " + std::to_string(f.depth.width()) +
                                   " (" + p.string() + ")");
  if (f.depth.height() != f.camera.height)
    return Status::InvalidArgument("camera.height: " + std::to_string(f.camera.height) +
                                   " does not match the depth image height " + std::to_string(f.depth.height()) +
                                   " (" + p.string() + ")");
  return f;
}

Expected<Frame> LoadFrame(const std::string& json_path) {
  auto doc = ReadJsonFile(json_path);
  if (!doc.ok()) return doc.status();
  return ParseFrame(doc.value(), std::filesystem::path(json_path).parent_path().string());
}

}  // namespace paplan::core
