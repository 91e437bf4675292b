// paplan_ros: the planner as a ROS 1 node (roscpp), one scheduler::PlannerSession across frames.
//
// Subscribes (all in the world frame of the estimator, except the depth image):
//   depth        sensor_msgs/Image, 16UC1 (millimetres, times ~depth_scale_m) or 32FC1 (metres)
//   camera_info  sensor_msgs/CameraInfo: fx, fy, cx, cy (K), width, height of the depth camera
//   odometry     nav_msgs/Odometry: pose (p, q_WB) in the world, twist in child_frame_id, as
//                REP 105 says: the body frame, or the world when child_frame_id names the
//                header's frame (VINS-Fusion's odometry: both "world"). Odometry carries no
//                acceleration: the node estimates it (see AccelerationEstimate below)
//   landmarks    sensor_msgs/PointCloud2: the VIO's features (x, y, z float32), optionally with
//                a per-point id (a field "id", any integer or float datatype) and a 3×3 position
//                covariance, m² (fields c_00 ... c_22, all nine, or ROVIO's upper triangle
//                c_00, c_01, c_02, c_11, c_12, c_22); other fields are ignored (ParseCloud2)
//   landmarks_cloud  sensor_msgs/PointCloud (the older message, VINS-Fusion's point_cloud):
//                the points, with ids from a channel "id" or from VINS-Fusion's keyframe
//                layout, one channel per point whose fifth value is the id (ParseCloud1)
//                Both landmark topics are in the world frame, unless the cloud's frame_id is the
//                odometry's child frame (ROVIO's rovio/pcl is in its IMU frame, as its odometry's
//                child_frame_id): then the latest odometry pose moves it into the world. The
//                last cloud of either topic is the features of the frames that follow; a point
//                with a non-finite position, id or covariance is dropped with them.
//   goal         geometry_msgs/PoseStamped: its position
// Publishes, after every planned frame:
//   trajectory   trajectory_msgs/MultiDOFJointTrajectory: the trajectory being flown (the
//                incumbent), from the frame's capture time, sampled at 100 Hz (position,
//                velocity, acceleration; the rotation is the planned yaw ψ about z, SPEC §3 and
//                core/yaw_policy.h, with ψ̇ as the angular velocity's z)
//   path         nav_msgs/Path: the same positions
//   markers      visualization_msgs/MarkerArray for rviz (launch/paplan.rviz), built only while
//                the topic has subscribers: namespaces "pyramids" (the frame's RAPPIDS pyramids,
//                LINE_LIST), "candidates" (up to ~markers_max_candidates end points, POINTS,
//                evaluated ones by c_tot on a colour ramp, the others by their reason),
//                "trajectory" (LINE_STRIP through the published trajectory's points) and
//                "features" (the frame's features in the depth camera's view, POINTS)
//   config       std_msgs/String, latched: the resolved planner configuration (JSON, every
//                option; core::PlannerConfigJson), published once at start
//   counters     std_msgs/String: one `paplan run` output line (JSON, tools/cli_common.h
//                StepJson) plus "dropped" and "rejected" (the node's counts so far), "state"
//                (p, v, a, R_WB: the state the frame was planned from), the frame's
//                "landmarks", "landmarks_with_id" and "landmarks_with_covariance" (how many
//                features it was planned with, and how many of them carried an id and a
//                covariance), "candidates_recorded" (the frame's recorded candidates: zero
//                unless markers were built) and "markers_published" (MarkerArrays so far)
// Parameters (private): ~planner/<name> with the FRAME.json `planner` names (profile, k_perc,
// budget_ms, candidates, radius_plan, ...; the flight profile's defaults, docs/configuration.md), ~camera/<name> for the camera fields that
// CameraInfo does not carry (exposure_s, sigma_px, R_BC, t_BC, z_min, z_max), ~depth_scale_m
// (1e-3), ~backend ("" = fastest), ~frame_id ("world"), ~period_s (1/15: the frame period),
// ~estimate_acceleration (true; false: the acceleration is taken as zero), ~acceleration_tau_s
// (0.1: the time constant of its low-pass filter, s; 0: the raw difference), ~markers (true:
// advertise `markers`), ~markers_max_candidates (200).
// A bad parameter ends the node with one line naming it (e.g. "~planner.radius_plan: ...").
// A bad message (wrong encoding, a size that does not match its header, non-finite odometry, a
// landmark cloud with a field of the wrong datatype or part of the covariance fields)
// is logged and skipped ("rejected"); a depth frame older than the odometry by more than one
// period is dropped ("dropped"): the state it would be planned from is not its own.
#include <ros/ros.h>

#include <geometry_msgs/PoseStamped.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/ColorRGBA.h>
#include <std_msgs/String.h>
#include <trajectory_msgs/MultiDOFJointTrajectory.h>
#include <visualization_msgs/MarkerArray.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "cli_common.h"
#include "paplan/core/config.h"
#include "paplan/core/planner_options.h"
#include "paplan/core/flatness.h"
#include "paplan/core/yaw_policy.h"
#include "paplan/scheduler/planner_session.h"

namespace paplan::ros_node {

namespace {

using nlohmann::json;

// A ROS parameter (XmlRpc) as JSON, so that the CLI's readers check it.
json ToJson(XmlRpc::XmlRpcValue& v) {
  switch (v.getType()) {
    case XmlRpc::XmlRpcValue::TypeBoolean: return static_cast<bool>(v);
    case XmlRpc::XmlRpcValue::TypeInt: return static_cast<int>(v);
    case XmlRpc::XmlRpcValue::TypeDouble: return static_cast<double>(v);
    case XmlRpc::XmlRpcValue::TypeString: return static_cast<std::string>(v);
    case XmlRpc::XmlRpcValue::TypeArray: {
      json a = json::array();
      for (int i = 0; i < v.size(); ++i) a.push_back(ToJson(v[i]));
      return a;
    }
    case XmlRpc::XmlRpcValue::TypeStruct: {
      json o = json::object();
      for (auto& kv : v) o[kv.first] = ToJson(kv.second);
      return o;
    }
    default: return nullptr;
  }
}

json ParamObject(const ros::NodeHandle& nh, const std::string& name) {
  XmlRpc::XmlRpcValue v;
  if (!nh.getParam(name, v)) return json::object();
  return ToJson(v);
}

bool Finite(const core::Vec3& v) { return v.allFinite(); }

// ROS 1 frame names without the leading '/' of the old tf prefixes ("/imu" is "imu").
std::string FrameName(const std::string& f) { return !f.empty() && f[0] == '/' ? f.substr(1) : f; }

// The VIO's features as one landmark message brings them: FrameData's features with their ids
// and covariances, each of those empty or parallel to features.
struct Landmarks {
  std::vector<core::Vec3> features;
  std::vector<std::int64_t> ids;
  std::vector<core::Mat3> covariances;
};

// A landmark id as an integer: false unless v is an integral number that int64 holds.
bool IdOf(double v, std::int64_t* id) {
  if (!(std::fabs(v) < 9.2e18) || v != std::trunc(v)) return false;
  *id = static_cast<std::int64_t>(v);
  return true;
}

// Bytes per value of a PointField datatype; 0 for a datatype ROS does not define.
std::size_t DatatypeSize(std::uint8_t t) {
  using sensor_msgs::PointField;
  switch (t) {
    case PointField::INT8:
    case PointField::UINT8: return 1;
    case PointField::INT16:
    case PointField::UINT16: return 2;
    case PointField::INT32:
    case PointField::UINT32:
    case PointField::FLOAT32: return 4;
    case PointField::FLOAT64: return 8;
    default: return 0;
  }
}

template <typename T>
double Load(const std::uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return static_cast<double>(v);
}

// The value at p of a field of datatype t (a little-endian cloud on a little-endian host).
double LoadField(const std::uint8_t* p, std::uint8_t t) {
  using sensor_msgs::PointField;
  switch (t) {
    case PointField::INT8: return Load<std::int8_t>(p);
    case PointField::UINT8: return Load<std::uint8_t>(p);
    case PointField::INT16: return Load<std::int16_t>(p);
    case PointField::UINT16: return Load<std::uint16_t>(p);
    case PointField::INT32: return Load<std::int32_t>(p);
    case PointField::UINT32: return Load<std::uint32_t>(p);
    case PointField::FLOAT32: return Load<float>(p);
    default: return Load<double>(p);
  }
}

// The landmarks of a PointCloud2. Fields read (others, such as ROVIO's camId, rgb, status,
// bearing b_x..b_z, distance d and its variance c_d, are ignored):
//   x, y, z   float32, m
//   id        optional, one value of any integer or float datatype, integral
//   c_ij      optional, float32 or float64, the position covariance (m²): all nine c_00 ... c_22
//             (row i, column j), or the upper triangle c_00, c_01, c_02, c_11, c_12, c_22 of a
//             symmetric one, as ROVIO's rovio/pcl writes it; any other subset is malformed.
// Points are read by field offset, row by row (row_step), so padded rows and any field order
// work. A field that does not fit in point_step, a datatype other than these, a non-integral
// id or a big-endian cloud make the cloud malformed: an error naming it.
core::Expected<Landmarks> ParseCloud2(const sensor_msgs::PointCloud2& m) {
  using sensor_msgs::PointField;
  if (static_cast<std::size_t>(m.row_step) * m.height != m.data.size() ||
      static_cast<std::size_t>(m.point_step) * m.width > m.row_step)
    return core::Status::InvalidArgument("data size " + std::to_string(m.data.size()) + " does not match the header");
  if (m.is_bigendian) return core::Status::InvalidArgument("big-endian clouds are not supported");
  auto find = [&](const std::string& name) -> const PointField* {
    for (const PointField& f : m.fields)
      if (f.name == name) return &f;
    return nullptr;
  };
  // A field the node reads: a known datatype (float only: FLOAT32/FLOAT64), inside the point.
  auto check = [&](const PointField& f, bool float_only) -> core::Status {
    const std::size_t size = DatatypeSize(f.datatype);
    if (size == 0 || (float_only && f.datatype != PointField::FLOAT32 && f.datatype != PointField::FLOAT64))
      return core::Status::InvalidArgument("field \"" + f.name + "\" has datatype " + std::to_string(f.datatype) +
                                           (float_only ? "; needs float32 (7) or float64 (8)"
                                                       : "; needs an integer or float datatype (1 to 8)"));
    if (static_cast<std::size_t>(f.offset) + size > m.point_step)
      return core::Status::InvalidArgument("field \"" + f.name + "\" at offset " + std::to_string(f.offset) +
                                           " does not fit in point_step " + std::to_string(m.point_step));
    return core::Status::Ok();
  };
  const PointField* xyz[3] = {find("x"), find("y"), find("z")};
  for (const PointField* f : xyz)
    if (!f || f->datatype != PointField::FLOAT32) return core::Status::InvalidArgument("needs float32 fields x, y, z");
  for (const PointField* f : xyz)
    if (core::Status st = check(*f, true); !st.ok()) return st;
  const PointField* id = find("id");
  if (id)
    if (core::Status st = check(*id, false); !st.ok()) return st;
  const PointField* cov[3][3];
  int n_cov = 0;
  bool upper = true;  // exactly the upper triangle
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      cov[i][j] = find("c_" + std::to_string(i) + std::to_string(j));
      if (cov[i][j]) {
        ++n_cov;
        if (core::Status st = check(*cov[i][j], true); !st.ok()) return st;
      }
      if ((cov[i][j] != nullptr) != (j >= i)) upper = false;
    }
  if (n_cov > 0 && n_cov < 9 && !upper) {
    std::string have;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (cov[i][j]) have += (have.empty() ? "" : ", ") + cov[i][j]->name;
    return core::Status::InvalidArgument("partial covariance fields (" + have +
                                         "): needs all of c_00 ... c_22 or the upper triangle c_00, c_01, c_02, "
                                         "c_11, c_12, c_22");
  }
  Landmarks out;
  for (std::uint32_t r = 0; r < m.height; ++r)
    for (std::uint32_t c = 0; c < m.width; ++c) {
      const std::uint8_t* pt = m.data.data() + static_cast<std::size_t>(r) * m.row_step +
                               static_cast<std::size_t>(c) * m.point_step;
      const core::Vec3 f(Load<float>(pt + xyz[0]->offset), Load<float>(pt + xyz[1]->offset),
                         Load<float>(pt + xyz[2]->offset));
      if (!Finite(f)) continue;
      std::int64_t id_value = 0;
      if (id) {
        const double v = LoadField(pt + id->offset, id->datatype);
        if (!std::isfinite(v)) continue;
        if (!IdOf(v, &id_value))
          return core::Status::InvalidArgument("point " + std::to_string(r * m.width + c) + ": id " +
                                               std::to_string(v) + " is not an integer");
      }
      core::Mat3 C = core::Mat3::Zero();
      if (n_cov > 0) {
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) {
            const PointField* fc = cov[i][j] ? cov[i][j] : cov[j][i];  // the upper triangle: symmetric
            C(i, j) = LoadField(pt + fc->offset, fc->datatype);
          }
        if (!C.allFinite()) continue;
      }
      out.features.push_back(f);
      if (id) out.ids.push_back(id_value);
      if (n_cov > 0) out.covariances.push_back(C);
    }
  return out;
}

// The landmarks of a sensor_msgs/PointCloud (geometry_msgs/Point32 points, float32 channels),
// as VINS-Fusion publishes them. Ids come from a channel named "id" (one value per point), or,
// without one, from VINS-Fusion's keyframe_point layout: one unnamed channel per point holding
// (x, y normalised, u, v, id), the id fifth. VINS-Fusion's point_cloud has no channels: points
// only. Other channels are ignored; an "id" channel of the wrong length or with a non-integral
// value makes the cloud malformed.
core::Expected<Landmarks> ParseCloud1(const sensor_msgs::PointCloud& m) {
  const std::vector<float>* id_channel = nullptr;
  for (const sensor_msgs::ChannelFloat32& ch : m.channels) {
    if (ch.name != "id") continue;
    if (id_channel) return core::Status::InvalidArgument("two channels named \"id\"");
    if (ch.values.size() != m.points.size())
      return core::Status::InvalidArgument("channel \"id\" has " + std::to_string(ch.values.size()) + " values for " +
                                           std::to_string(m.points.size()) + " points");
    id_channel = &ch.values;
  }
  const bool keyframe_layout =
      !id_channel && !m.points.empty() && m.channels.size() == m.points.size() &&
      std::all_of(m.channels.begin(), m.channels.end(),
                  [](const sensor_msgs::ChannelFloat32& ch) { return ch.name.empty() && ch.values.size() == 5; });
  const bool with_ids = id_channel || keyframe_layout;
  Landmarks out;
  for (std::size_t i = 0; i < m.points.size(); ++i) {
    const core::Vec3 f(m.points[i].x, m.points[i].y, m.points[i].z);
    if (!Finite(f)) continue;
    std::int64_t id = 0;
    if (with_ids) {
      const double v = id_channel ? (*id_channel)[i] : m.channels[i].values[4];
      if (!std::isfinite(v)) continue;
      if (!IdOf(v, &id))
        return core::Status::InvalidArgument("point " + std::to_string(i) + ": id " + std::to_string(v) +
                                             " is not an integer");
      out.ids.push_back(id);
    }
    out.features.push_back(f);
  }
  return out;
}

// The vehicle's acceleration in the world frame, from the odometry's velocities: the finite
// difference of the world-frame velocity over consecutive messages, a_k = (v_k − v_{k−1}) / Δt,
// low-pass filtered to the first order with time constant tau: a ← a + (1 − e^(−Δt/tau)) (a_k − a),
// the filter's exact response to a_k held over Δt, so the same tau holds at any odometry rate
// (tau = 0: the raw difference). A constant acceleration is estimated exactly from the second
// message on: the filter starts at the first difference, not at zero.
// The planner starts every candidate at this acceleration (SPEC §2: a min-jerk trajectory from
// (p, v, a)), so a zero guess is a jump in the commanded thrust whenever the vehicle
// accelerates. A message whose stamp does not advance is left out of the difference; after a gap
// of more than kMaxGapS the estimate restarts (a difference across a dropout is not the
// acceleration of either end), and until then it is zero.
class AccelerationEstimate {
 public:
  static constexpr double kMaxGapS = 0.5;

  explicit AccelerationEstimate(double tau_s) : tau_s_(tau_s) {}

  // The estimate after the velocity v_W at time t (s).
  core::Vec3 Update(double t, const core::Vec3& v_W) {
    if (last_t_ && t <= *last_t_) return a_.value_or(core::Vec3::Zero());
    if (last_t_ && t - *last_t_ <= kMaxGapS) {
      const double dt = t - *last_t_;
      const core::Vec3 raw = (v_W - last_v_) / dt;
      a_ = a_ ? core::Vec3(*a_ + (1.0 - std::exp(-dt / tau_s_)) * (raw - *a_)) : raw;
    } else {
      a_.reset();
    }
    last_t_ = t;
    last_v_ = v_W;
    return a_.value_or(core::Vec3::Zero());
  }

 private:
  double tau_s_;
  std::optional<double> last_t_;
  core::Vec3 last_v_ = core::Vec3::Zero();
  std::optional<core::Vec3> a_;
};

geometry_msgs::Point PointMsg(const core::Vec3& p) {
  geometry_msgs::Point m;
  m.x = p.x();
  m.y = p.y();
  m.z = p.z();
  return m;
}

std_msgs::ColorRGBA Rgba(float r, float g, float b, float a = 1.0f) {
  std_msgs::ColorRGBA c;
  c.r = r;
  c.g = g;
  c.b = b;
  c.a = a;
  return c;
}

// The colour of cost s in [0, 1] (0: the cheapest shown): dark violet, teal, yellow, linear
// between, after viridis's ends and middle, so that cost reads as brightness.
std_msgs::ColorRGBA CostRamp(double s) {
  static constexpr float kStops[3][3] = {{0.267f, 0.005f, 0.329f}, {0.128f, 0.567f, 0.551f}, {0.993f, 0.906f, 0.144f}};
  s = std::clamp(s, 0.0, 1.0);
  const int k = s < 0.5 ? 0 : 1;
  const float w = static_cast<float>(2.0 * s - k);
  return Rgba(kStops[k][0] + w * (kStops[k + 1][0] - kStops[k][0]), kStops[k][1] + w * (kStops[k + 1][1] - kStops[k][1]),
              kStops[k][2] + w * (kStops[k + 1][2] - kStops[k][2]));
}

// A candidate that was not evaluated, by its SPEC §9 counter: colliding red, infeasible grey,
// perception-degenerate orange, pruned (never rejected, only outranked) faint white.
std_msgs::ColorRGBA ReasonColour(core::Stage stage) {
  const char* name = scheduler::CounterName(stage);
  const std::string n = name ? name : "";
  if (n == "colliding") return Rgba(0.9f, 0.1f, 0.1f);
  if (n == "infeasible") return Rgba(0.55f, 0.55f, 0.55f);
  if (n == "perception_degenerate") return Rgba(1.0f, 0.55f, 0.0f);
  return Rgba(1.0f, 1.0f, 1.0f, 0.3f);
}

visualization_msgs::Marker MakeMarker(const std_msgs::Header& header, const char* ns, int type, double scale,
                                      const std_msgs::ColorRGBA& colour) {
  visualization_msgs::Marker mk;
  mk.header = header;
  mk.ns = ns;
  mk.id = 0;
  mk.type = type;
  mk.action = visualization_msgs::Marker::ADD;
  mk.pose.orientation.w = 1.0;
  mk.scale.x = mk.scale.y = mk.scale.z = scale;
  mk.color = colour;
  return mk;
}

class Node {
 public:
  Node(ros::NodeHandle& nh, ros::NodeHandle& pnh) {
    const json planner = ParamObject(pnh, "planner");
    config_ = tools::ValueOrThrow(core::ParsePlannerConfig(planner, "~planner"));
    camera_params_ = ParamObject(pnh, "camera");
    pnh.param("depth_scale_m", depth_scale_m_, 1e-3);
    pnh.param("frame_id", frame_id_, std::string("world"));
    pnh.param("period_s", period_s_, core::kFramePeriodS);
    pnh.param("estimate_acceleration", estimate_acceleration_, true);
    double tau_s = 0.1;
    pnh.param("acceleration_tau_s", tau_s, tau_s);
    std::string backend;
    pnh.param("backend", backend, std::string());
    pnh.param("markers", markers_, true);
    pnh.param("markers_max_candidates", markers_max_candidates_, 200);
    if (!(std::isfinite(depth_scale_m_) && depth_scale_m_ > 0.0))
      throw tools::UsageError("~depth_scale_m: must be a finite number > 0");
    if (!(std::isfinite(period_s_) && period_s_ > 0.0)) throw tools::UsageError("~period_s: must be a finite number > 0");
    if (!(std::isfinite(tau_s) && tau_s >= 0.0))
      throw tools::UsageError("~acceleration_tau_s: must be a finite number >= 0");
    if (markers_max_candidates_ < 0) throw tools::UsageError("~markers_max_candidates: must be >= 0");
    acceleration_.emplace(tau_s);
    backend_ = tools::ResolveBackend(backend);
    session_ = std::make_unique<scheduler::PlannerSession>(config_, backend_);

    trajectory_pub_ = nh.advertise<trajectory_msgs::MultiDOFJointTrajectory>("trajectory", 1);
    path_pub_ = nh.advertise<nav_msgs::Path>("path", 1);
    counters_pub_ = nh.advertise<std_msgs::String>("counters", 10);
    // The resolved planner configuration (core/planner_options.h), latched: what the parameters
    // gave, every option named, as `paplan config` prints it.
    config_pub_ = nh.advertise<std_msgs::String>("config", 1, /*latch=*/true);
    std_msgs::String resolved;
    resolved.data = core::PlannerConfigJson(config_).dump();
    config_pub_.publish(resolved);
    if (markers_) markers_pub_ = nh.advertise<visualization_msgs::MarkerArray>("markers", 1);
    subs_.push_back(nh.subscribe("camera_info", 1, &Node::OnCameraInfo, this));
    subs_.push_back(nh.subscribe("odometry", 10, &Node::OnOdometry, this));
    subs_.push_back(nh.subscribe("landmarks", 1, &Node::OnLandmarks, this));
    subs_.push_back(nh.subscribe("landmarks_cloud", 1, &Node::OnLandmarksCloud, this));
    subs_.push_back(nh.subscribe("goal", 1, &Node::OnGoal, this));
    subs_.push_back(nh.subscribe("depth", 1, &Node::OnDepth, this));
    ROS_INFO("paplan_ros: backend %s, %s mode, acceleration %s", kernels::ToString(backend_),
             scheduler::DeterministicMode(config_) ? "deterministic" : "budget",
             estimate_acceleration_ ? "from the odometry's twist" : "taken as zero");
  }

 private:
  void Reject(const char* topic, const std::string& why) {
    ++rejected_;
    ROS_ERROR("paplan_ros: %s: %s; message skipped", topic, why.c_str());
  }

  void OnCameraInfo(const sensor_msgs::CameraInfo& m) {
    json cam = camera_params_;
    cam["fx"] = m.K[0];
    cam["fy"] = m.K[4];
    cam["cx"] = m.K[2];
    cam["cy"] = m.K[5];
    cam["width"] = m.width;
    cam["height"] = m.height;
    auto parsed = core::ParseCamera(cam, "camera_info");
    if (!parsed.ok()) return Reject("camera_info", parsed.status().message());
    camera_ = *parsed;
  }

  void OnOdometry(const nav_msgs::Odometry& m) {
    const auto& p = m.pose.pose.position;
    const auto& q = m.pose.pose.orientation;
    const auto& v = m.twist.twist.linear;
    const core::Vec3 pos(p.x, p.y, p.z), twist(v.x, v.y, v.z);
    const Eigen::Quaterniond quat(q.w, q.x, q.y, q.z);
    if (!Finite(pos) || !Finite(twist) || !quat.coeffs().allFinite())
      return Reject("odometry", "non-finite pose or twist");
    if (!(quat.norm() > 1e-6)) return Reject("odometry", "zero quaternion");
    core::VehicleState st;
    st.p = pos;
    st.R_WB = quat.normalized().toRotationMatrix();
    // REP 105: the twist is in child_frame_id, the body frame; VINS-Fusion names the world there.
    const std::string child = FrameName(m.child_frame_id), parent = FrameName(m.header.frame_id);
    const bool twist_in_world = !child.empty() && child == parent;
    st.v = twist_in_world ? twist : core::Vec3(st.R_WB * twist);
    body_frame_ = twist_in_world ? std::string() : child;
    const double t = m.header.stamp.toSec();
    const core::Vec3 a = acceleration_->Update(t, st.v);
    st.a = estimate_acceleration_ ? a : core::Vec3::Zero();
    state_ = st;
    odometry_stamp_ = t;
  }

  void OnLandmarks(const sensor_msgs::PointCloud2& m) {
    auto parsed = ParseCloud2(m);
    if (!parsed.ok()) return Reject("landmarks", parsed.status().message());
    KeepLandmarks("landmarks", m.header.frame_id, std::move(*parsed));
  }

  void OnLandmarksCloud(const sensor_msgs::PointCloud& m) {
    auto parsed = ParseCloud1(m);
    if (!parsed.ok()) return Reject("landmarks_cloud", parsed.status().message());
    KeepLandmarks("landmarks_cloud", m.header.frame_id, std::move(*parsed));
  }

  // The features of the frames that follow, in the world: a cloud in the odometry's body frame
  // (its child_frame_id, e.g. ROVIO's IMU frame) is moved there with the latest odometry pose,
  // x_W = R_WB x_B + p and Σ_W = R_WB Σ_B R_WBᵀ.
  void KeepLandmarks(const char* topic, const std::string& frame_id, Landmarks l) {
    const std::string frame = FrameName(frame_id);
    if (!frame.empty() && frame == body_frame_) {
      if (!state_) return Reject(topic, "in the body frame \"" + frame + "\" before any odometry");
      const core::Mat3& R = state_->R_WB;
      for (core::Vec3& f : l.features) f = R * f + state_->p;
      for (core::Mat3& C : l.covariances) C = R * C * R.transpose();
    }
    landmarks_ = std::move(l);
  }

  void OnGoal(const geometry_msgs::PoseStamped& m) {
    const core::Vec3 g(m.pose.position.x, m.pose.position.y, m.pose.position.z);
    if (!Finite(g)) return Reject("goal", "non-finite position");
    goal_ = g;
  }

  void OnDepth(const sensor_msgs::Image& m) {
    const auto arrival = scheduler::PlannerSession::Clock::now();
    int type = 0;
    std::size_t bpp = 0;
    if (m.encoding == "16UC1" || m.encoding == "mono16") {
      type = CV_16UC1;
      bpp = 2;
    } else if (m.encoding == "32FC1") {
      type = CV_32FC1;
      bpp = 4;
    } else {
      return Reject("depth", "encoding \"" + m.encoding + "\" is not 16UC1 or 32FC1");
    }
    if (m.is_bigendian) return Reject("depth", "big-endian images are not supported");
    if (m.width == 0 || m.height == 0 || m.step < m.width * bpp ||
        static_cast<std::size_t>(m.step) * m.height != m.data.size())
      return Reject("depth", std::to_string(m.width) + "x" + std::to_string(m.height) + " " + m.encoding + " with step " +
                                 std::to_string(m.step) + " does not match its " + std::to_string(m.data.size()) +
                                 " bytes");
    if (!camera_ || !state_ || !goal_) {
      ROS_WARN_THROTTLE(2.0, "paplan_ros: waiting for camera_info, odometry and goal");
      return;
    }
    if (static_cast<int>(m.width) != camera_->width || static_cast<int>(m.height) != camera_->height)
      return Reject("depth", std::to_string(m.width) + "x" + std::to_string(m.height) +
                                 " does not match camera_info " + std::to_string(camera_->width) + "x" +
                                 std::to_string(camera_->height));
    const double t = m.header.stamp.toSec();
    if (odometry_stamp_ - t > period_s_) {
      ++dropped_;
      ROS_WARN("paplan_ros: depth frame at %.3f s is %.3f s older than the odometry; dropped", t, odometry_stamp_ - t);
      return;
    }
    if (last_t_ && t < *last_t_) return Reject("depth", "stamp goes back in time");

    const cv::Mat mat(static_cast<int>(m.height), static_cast<int>(m.width), type, const_cast<std::uint8_t*>(m.data.data()),
                      m.step);
    auto depth = core::DepthImage::FromMat(mat, depth_scale_m_, config_.depth);
    if (!depth.ok()) return Reject("depth", depth.status().message());
    scheduler::FrameData frame;
    frame.camera = *camera_;
    frame.state = *state_;
    frame.yaw = core::YawOfAttitude(state_->R_WB);  // SPEC §3's ψ
    frame.goal = *goal_;
    frame.features = landmarks_.features;
    frame.feature_ids = landmarks_.ids;
    frame.feature_covariances = landmarks_.covariances;
    // The candidates are recorded only for rviz: it costs memory and time per candidate.
    const bool build_markers = markers_ && markers_pub_.getNumSubscribers() > 0;
    frame.record_candidates = build_markers;
    // The session plans its k-th frame with FrameSeed(planner.seed, k), as `paplan run` does.
    const auto step = session_->Step(frame, *depth, t, arrival);
    if (!step.ok()) return Reject("depth", step.status().message());
    last_t_ = t;

    std::optional<trajectory_msgs::MultiDOFJointTrajectory> published;
    if (session_->incumbent()) published = Publish(*session_->incumbent(), frame.goal, m.header.stamp, t);
    if (build_markers) PublishMarkers(*step, frame, m.header.stamp, published ? &*published : nullptr);

    json out = tools::StepJson(*step, session_->incumbent(), t, backend_);
    out["dropped"] = dropped_;
    out["rejected"] = rejected_;
    // The state the frame was planned from (odometry with the estimated acceleration), so that
    // a log or a test can replay the frame through `paplan run` or Python.
    json rows = json::array();
    for (int r = 0; r < 3; ++r) rows.push_back({frame.state.R_WB(r, 0), frame.state.R_WB(r, 1), frame.state.R_WB(r, 2)});
    out["state"] = {{"p", {frame.state.p.x(), frame.state.p.y(), frame.state.p.z()}},
                    {"v", {frame.state.v.x(), frame.state.v.y(), frame.state.v.z()}},
                    {"a", {frame.state.a.x(), frame.state.a.y(), frame.state.a.z()}},
                    {"R_WB", rows}};
    out["landmarks"] = frame.features.size();
    out["landmarks_with_id"] = frame.feature_ids.size();
    out["landmarks_with_covariance"] = frame.feature_covariances.size();
    out["candidates_recorded"] = step->frame.candidates.size();
    out["markers_published"] = markers_published_;
    std_msgs::String s;
    s.data = out.dump();
    counters_pub_.publish(s);
  }

  // The frame for rviz, in frame_id: its pyramids, a sample of its candidates, the trajectory
  // just published (nullptr: none) and the features in view. A namespace with nothing to show
  // this frame deletes its marker.
  void PublishMarkers(const scheduler::StepResult& step, const scheduler::FrameData& frame, const ros::Time& stamp,
                      const trajectory_msgs::MultiDOFJointTrajectory* trajectory) {
    using visualization_msgs::Marker;
    std_msgs::Header header;
    header.stamp = stamp;
    header.frame_id = frame_id_;
    visualization_msgs::MarkerArray array;

    // The pyramids are in the capture's camera frame: x_W = R_WC x_C + t_WC. Each is drawn as
    // its four edges from the apex and its base, the base cut at the deepest point a candidate's
    // ball reaches (a pyramid's base may be at infinity, where nothing is checked anyway).
    Marker pyramids = MakeMarker(header, "pyramids", Marker::LINE_LIST, 0.01, Rgba(0.2f, 0.8f, 1.0f, 0.6f));
    if (const scheduler::FrameCollisionStage* stage = session_->last_collision()) {
      const core::PyramidSet& set = stage->pyramid_set();
      const double reach = config_.sampling.depth_max + config_.radius_plan;
      const core::Vec3 apex = stage->t_WC();
      for (int i = 0; i < set.size(); ++i) {
        const core::Pyramid& p = set.pyramid(i);
        const double z = std::min(p.base, reach);
        const double xs[4] = {p.left, p.right, p.right, p.left}, ys[4] = {p.top, p.top, p.bottom, p.bottom};
        core::Vec3 corner[4];
        for (int k = 0; k < 4; ++k) corner[k] = stage->R_WC() * core::Vec3(xs[k] * z, ys[k] * z, z) + apex;
        for (int k = 0; k < 4; ++k) {
          pyramids.points.push_back(PointMsg(apex));
          pyramids.points.push_back(PointMsg(corner[k]));
          pyramids.points.push_back(PointMsg(corner[k]));
          pyramids.points.push_back(PointMsg(corner[(k + 1) % 4]));
        }
      }
    }

    // An even sample of the candidates by id; the evaluated ones coloured by c_tot from the
    // sample's cheapest to its dearest.
    Marker candidates = MakeMarker(header, "candidates", Marker::POINTS, 0.06, Rgba(1.0f, 1.0f, 1.0f));
    const std::vector<scheduler::CandidateRecord>& records = step.frame.candidates;
    const std::size_t n = std::min(records.size(), static_cast<std::size_t>(markers_max_candidates_));
    std::vector<const scheduler::CandidateRecord*> sample;
    for (std::size_t i = 0; i < n; ++i) sample.push_back(&records[i * records.size() / n]);
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const auto* c : sample)
      if (c->stage == core::Stage::kEvaluated && std::isfinite(c->c_tot)) {
        lo = std::min(lo, c->c_tot);
        hi = std::max(hi, c->c_tot);
      }
    for (const auto* c : sample) {
      candidates.points.push_back(PointMsg(c->pf));
      const bool costed = c->stage == core::Stage::kEvaluated && std::isfinite(c->c_tot);
      candidates.colors.push_back(costed ? CostRamp(hi > lo ? (c->c_tot - lo) / (hi - lo) : 0.0) : ReasonColour(c->stage));
    }

    // The published points themselves, so that the line is the trajectory flown.
    Marker line = MakeMarker(header, "trajectory", Marker::LINE_STRIP, 0.04, Rgba(1.0f, 0.85f, 0.0f));
    if (trajectory)
      for (const auto& pt : trajectory->points) {
        geometry_msgs::Point q;
        q.x = pt.transforms[0].translation.x;
        q.y = pt.transforms[0].translation.y;
        q.z = pt.transforms[0].translation.z;
        line.points.push_back(q);
      }
    if (line.points.size() < 2) line.points.clear();

    // In view: in front of the depth camera within its visibility range and inside its image.
    Marker features = MakeMarker(header, "features", Marker::POINTS, 0.08, Rgba(0.1f, 1.0f, 0.3f));
    if (const scheduler::FrameCollisionStage* stage = session_->last_collision()) {
      const core::Mat3 R_CW = stage->R_WC().transpose();
      for (const core::Vec3& f : frame.features) {
        const core::Vec3 c = R_CW * (f - stage->t_WC());
        if (!(c.z() >= frame.camera.z_min && c.z() <= frame.camera.z_max)) continue;
        const core::Vec2 uv = frame.camera.Project(c);
        if (frame.camera.InImage(uv.x(), uv.y())) features.points.push_back(PointMsg(f));
      }
    }

    for (Marker* mk : {&pyramids, &candidates, &line, &features}) {
      if (mk->points.empty()) mk->action = Marker::DELETE;
      array.markers.push_back(std::move(*mk));
    }
    markers_pub_.publish(array);
    ++markers_published_;
  }

  // The incumbent from time t on, at 100 Hz; returns what it published.
  trajectory_msgs::MultiDOFJointTrajectory Publish(const scheduler::Incumbent& inc, const core::Vec3& goal,
                                                   const ros::Time& stamp, double t) {
    constexpr double kDt = 0.01;
    const core::Trajectory traj = inc.trajectory();
    const core::YawProfile yaw(traj, session_->config().yaw_policy(goal), inc.choice.yaw0, inc.choice.yaw_end,
                               inc.choice.yaw_rate0, inc.choice.yaw_acc0);
    trajectory_msgs::MultiDOFJointTrajectory jt;
    nav_msgs::Path path;
    jt.header.stamp = path.header.stamp = stamp;
    jt.header.frame_id = path.header.frame_id = frame_id_;
    jt.joint_names.push_back("base_link");
    const double t0 = t - inc.t_start;
    for (double s = std::max(0.0, t0); s <= inc.choice.T + 1e-9; s += kDt) {
      const core::Vec3 p = traj.Position(s), v = traj.Velocity(s), a = traj.Acceleration(s);
      double psi, psi_rate;
      yaw.Evaluate(traj, s, &psi, &psi_rate);
      trajectory_msgs::MultiDOFJointTrajectoryPoint pt;
      geometry_msgs::Transform tf;
      tf.translation.x = p.x();
      tf.translation.y = p.y();
      tf.translation.z = p.z();
      tf.rotation.w = std::cos(0.5 * psi);
      tf.rotation.z = std::sin(0.5 * psi);
      geometry_msgs::Twist vel, acc;
      vel.angular.z = psi_rate;
      vel.linear.x = v.x();
      vel.linear.y = v.y();
      vel.linear.z = v.z();
      acc.linear.x = a.x();
      acc.linear.y = a.y();
      acc.linear.z = a.z();
      pt.transforms.push_back(tf);
      pt.velocities.push_back(vel);
      pt.accelerations.push_back(acc);
      pt.time_from_start = ros::Duration(s - std::max(0.0, t0));
      jt.points.push_back(pt);
      geometry_msgs::PoseStamped ps;
      ps.header = path.header;
      ps.header.stamp = stamp + ros::Duration(s - std::max(0.0, t0));
      ps.pose.position.x = p.x();
      ps.pose.position.y = p.y();
      ps.pose.position.z = p.z();
      ps.pose.orientation = geometry_msgs::Quaternion();
      ps.pose.orientation.w = tf.rotation.w;
      ps.pose.orientation.z = tf.rotation.z;
      path.poses.push_back(ps);
    }
    trajectory_pub_.publish(jt);
    path_pub_.publish(path);
    return jt;
  }

  core::PlannerConfig config_;
  json camera_params_;
  double depth_scale_m_ = 1e-3, period_s_ = core::kFramePeriodS;
  bool estimate_acceleration_ = true;
  std::optional<AccelerationEstimate> acceleration_;
  std::string frame_id_;
  kernels::Backend backend_ = kernels::Backend::kScalar;
  std::unique_ptr<scheduler::PlannerSession> session_;
  std::optional<core::Camera> camera_;
  std::optional<core::VehicleState> state_;
  std::optional<core::Vec3> goal_;
  Landmarks landmarks_;
  std::string body_frame_;  // the odometry's child_frame_id, when its twist is in the body frame
  bool markers_ = true;
  int markers_max_candidates_ = 200;
  long long markers_published_ = 0;
  double odometry_stamp_ = -1e300;
  std::optional<double> last_t_;
  long long dropped_ = 0, rejected_ = 0;
  ros::Publisher trajectory_pub_, path_pub_, counters_pub_, config_pub_, markers_pub_;
  std::vector<ros::Subscriber> subs_;
};

}  // namespace
}  // namespace paplan::ros_node

int main(int argc, char** argv) {
  ros::init(argc, argv, "paplan_ros");
  ros::NodeHandle nh, pnh("~");
  try {
    paplan::ros_node::Node node(nh, pnh);
    ros::spin();
  } catch (const paplan::tools::UsageError& e) {
    std::fprintf(stderr, "paplan_ros: %s\n", e.what());
    return paplan::tools::kExitBadInput;
  }
  return 0;
}
