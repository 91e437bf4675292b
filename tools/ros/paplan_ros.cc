// paplan_ros: the planner as a ROS 1 node (roscpp), one scheduler::PlannerSession across frames.
//
// Subscribes (all in the world frame of the estimator, except the depth image):
//   depth        sensor_msgs/Image, 16UC1 (millimetres, times ~depth_scale_m) or 32FC1 (metres)
//   camera_info  sensor_msgs/CameraInfo: fx, fy, cx, cy (K), width, height of the depth camera
//   odometry     nav_msgs/Odometry: pose (p, q_WB) in the world, twist in child_frame_id, as
//                REP 105 says: the body frame, or the world when child_frame_id names the
//                header's frame (VINS-Fusion's odometry: both "world"). Odometry carries no
//                acceleration: the node estimates it (see AccelerationEstimate below). A pose
//                covariance that is not all zero gives the frame's position_std_m, the mean of
//                the square roots of its first three diagonal entries (x, y, z; unknown when
//                one of them is negative or not finite, as the "-1: unknown" convention writes it)
//   landmarks    sensor_msgs/PointCloud2: the VIO's features (x, y, z float32), optionally with
//                a per-point id (a field "id", any integer or float datatype) and a 3×3 position
//                covariance, m² (fields c_00 ... c_22, all nine, or ROVIO's upper triangle
//                c_00, c_01, c_02, c_11, c_12, c_22); other fields are ignored (ParseCloud2)
//   landmarks_cloud  sensor_msgs/PointCloud (the older message, VINS-Fusion's point_cloud):
//                the points, with ids from a channel "id" or from VINS-Fusion's keyframe
//                layout, one channel per point whose fifth value is the id (ParseCloud1)
//                Both landmark topics are in the world frame, unless the cloud's frame_id is the
//                odometry's child frame (ROVIO's rovio/pcl is in its IMU frame, as its odometry's
//                child_frame_id): then the odometry pose at the cloud's stamp (the latest at or
//                before it; the latest one for a cloud without a stamp) moves it into the world.
//                The last cloud of either topic is the features of the frames that follow; a
//                point with a non-finite position, id or covariance is dropped with them.
//   goal         geometry_msgs/PoseStamped: its position
// Publishes, for every frame the session steps (planned or held; counters also for a rejected
// one):
//   trajectory   trajectory_msgs/MultiDOFJointTrajectory: the trajectory being flown (the
//                incumbent), from the frame's capture time (header.stamp; the first point is the
//                incumbent at that time), sampled at 100 Hz and at its end (position, velocity,
//                acceleration; the rotation is the planned yaw ψ about z, SPEC §3 and
//                core/yaw_policy.h, with ψ̇ as the angular velocity's z): the last point is the
//                end, at rest; an incumbent that ended before the frame is that one point.
//                Every one starts within ~planner/off_track_m and ~planner/off_track_mps of the
//                state the frame was planned from: a state further from the incumbent than that
//                is off track, and the session re-plans the rest from it
//                (StepResult::faults.off_track), unless nothing clears from that state: then
//                the cleared trajectory being flown stays, and the controller takes the vehicle
//                back to it (docs/safety.md, "Faults in flight"; a warning); counters'
//                "published" says by how much it starts from the state. Every incumbent ends at rest (SPEC §2), so whatever
//                happens to the inputs, the last trajectory published ends at rest. Not
//                published for a rejected frame (the session is as before it)
//   path         nav_msgs/Path: the same positions
//   markers      visualization_msgs/MarkerArray for rviz (launch/paplan.rviz), built only while
//                the topic has subscribers: namespaces "pyramids" (the frame's RAPPIDS pyramids,
//                LINE_LIST), "candidates" (up to ~markers_max_candidates end points, POINTS,
//                evaluated ones by c_tot on a colour ramp, the others by their reason),
//                "trajectory" (LINE_STRIP through the published trajectory's points) and
//                "features" (the frame's features in the depth camera's view, POINTS)
//   config       std_msgs/String, latched: the resolved planner configuration (JSON, every
//                option; core::PlannerConfigJson), published once at start
//   counters     std_msgs/String, one per stepped frame: one `paplan run` output line (JSON,
//                tools/cli_common.h StepJson: "status" is "ok", "no_solution", "goal_reached",
//                "holding" or "rejected"; "faults" is the step's StepResult::faults: gap_s, gap,
//                track_error_m, track_error_mps, off_track, vio_lost, depth_valid, depth_blind,
//                starved, and reject_reason when rejected) plus
//                  "dropped"   depth frames dropped so far (not planned, below), and
//                              "dropped_reasons" {"late", "behind_odometry", "no_odometry",
//                              "waiting_for_inputs"}: the count of each
//                  "rejected"  messages rejected so far (a bad message on any topic, a depth
//                              frame the session rejects), and "rejected_reasons": per topic
//                              ("depth", "odometry", "landmarks", ...) and "out_of_order" /
//                              "duplicate" (a depth stamp before / equal to the last planned
//                              frame's)
//                  "depth_frames" {"received", "planned", "dropped", "rejected", "pending"}: every
//                              depth message received is exactly one of planned (stepped and
//                              not rejected, held frames included), dropped, rejected or still
//                              pending (later in the same batch), so received = planned +
//                              dropped + rejected + pending
//                  "stale_odometry" frames held so far because their odometry was stale
//                  "depth_timeouts" times so far the depth stopped for ~depth_timeout_s (not
//                              counting the wait for the first frame)
//                  "state"     (p, v, a, R_WB: the state the frame was planned from) and
//                              "odometry" {"stamp", "age_s", "position_std_m"}: the odometry
//                              message it came from (age_s: the frame's stamp minus its)
//                  "published" {"points", "start_error_m", "start_error_mps", "end_speed_mps"}:
//                              the trajectory published for the frame (null: none), how far
//                              its first point is from "state", and its end speed (0: at rest)
//                  the frame's "landmarks", "landmarks_with_id" and "landmarks_with_covariance"
//                  (how many features it was planned with, and how many of them carried an id
//                  and a covariance), "candidates_recorded" (the frame's recorded candidates:
//                  zero unless markers were built) and "markers_published" (MarkerArrays so far)
//
// Frames and faults. Every depth message is accounted for (counters' depth_frames):
//   - Queue: the depth subscription holds ~depth_queue_size (30) messages and its callback only
//     checks and keeps them, so while the node plans one frame the next ones wait, none lost
//     in roscpp's queue (that would take more than ~depth_queue_size frames during one plan).
//     After each plan the node takes what came in, in the order it came: a frame that one
//     received after it overtakes (a newer stamp) is dropped as "late", so the node always
//     plans the newest frame it has (at 30 Hz with a 60 ms budget: every other frame).
//   - Pairing: the odometry is kept for the last second (the subscription holds
//     ~odometry_queue_size, 200, messages), and each frame is planned from the odometry at its
//     stamp: the latest message at or before it, not interpolated, so a frame's state is the
//     same whatever came in since (odometry stamped after the image is never used for it).
//     A frame with no odometry at or before it is dropped ("no_odometry"); one stamped more
//     than ~max_depth_delay_s (0.25 s) before the newest odometry is dropped
//     ("behind_odometry": the vehicle has moved on); one before the camera_info, an odometry
//     and a goal have come is dropped ("waiting_for_inputs").
//   - Stale odometry: when the odometry at the frame's stamp is more than ~max_odometry_age_s
//     (3 ~period_s, 0.2 s: room for a VIO that publishes at 10 Hz) older than the frame,
//     the estimator is taken as lost: the node warns, counts it (stale_odometry) and steps the
//     session with FrameData::vio_lost, from the state the incumbent puts the vehicle in at the
//     frame's time (the stale odometry is not where it is; the last odometry when there is no
//     incumbent): the session takes the gentlest verified stop from there (status "holding")
//     and the node publishes it; it ends at rest. When the odometry comes back, planning goes
//     on from it (a state off the stop is re-planned from, off_track). A pose covariance over
//     ~planner/vio_max_std_m holds the same way.
//   - Out of order: the session rejects a frame whose stamp is not after the last planned
//     frame's (kRejected: status "rejected", faults.reject_reason; counted as "out_of_order" or
//     "duplicate", a warning): not planned, the session as before it; a counters line, no
//     trajectory.
//   - Odometry jumps: a state beyond off_track_m / off_track_mps of the incumbent (a jump of
//     the estimate, a gust) makes the session re-plan the rest from it (faults.off_track, a
//     warning); the trajectory published starts at the new state.
//   - Depth stops: a timer warns when no depth frame has come for ~depth_timeout_s (0.5 s),
//     saying where the last trajectory published ends at rest, and every 5 s after while it
//     lasts; the next frame reports the gap (faults.gap) and the node says depth is back.
// Warnings of one kind are logged at most every 2 s, with the count so far.
//
// Parameters (private): ~planner/<name> with the FRAME.json `planner` names (profile, k_perc,
// budget_ms, candidates, radius_plan, off_track_m, off_track_mps, frame_gap_s, vio_max_std_m,
// ...; the flight profile's defaults, docs/configuration.md), ~camera/<name> for the camera
// fields that CameraInfo does not carry (exposure_s, sigma_px, R_BC, t_BC, z_min, z_max),
// ~depth_scale_m (1e-3), ~backend ("" = fastest), ~frame_id ("world"), ~period_s (1/15: the
// depth frame period), ~estimate_acceleration (true; false: the acceleration is taken as zero),
// ~acceleration_tau_s (0.1: the time constant of its low-pass filter, s; 0: the raw
// difference), ~markers (true: advertise `markers`), ~markers_max_candidates (200), and the
// fault bounds above: ~depth_queue_size (30), ~odometry_queue_size (200), ~max_odometry_age_s
// (3 ~period_s), ~max_depth_delay_s (0.25), ~depth_timeout_s (0.5).
// A bad parameter ends the node with one line naming it (e.g. "~planner.radius_plan: ...").
// A bad message (wrong encoding, a size that does not match its header or camera_info,
// non-finite odometry, a landmark cloud with a field of the wrong datatype or part of the
// covariance fields) is logged and skipped ("rejected").
#include <ros/callback_queue.h>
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
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <deque>
#include <limits>
#include <map>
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


// The mean of the position standard deviations of an odometry pose covariance (row-major 6×6,
// x, y, z first), m: NaN when the covariance is all zero (not given) or a position variance is
// negative or not finite (unknown).
double PositionStd(const boost::array<double, 36>& c) {
  if (std::all_of(c.begin(), c.end(), [](double x) { return x == 0.0; })) return std::numeric_limits<double>::quiet_NaN();
  double sum = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double var = c[static_cast<std::size_t>(7 * i)];
    if (!(std::isfinite(var) && var >= 0.0)) return std::numeric_limits<double>::quiet_NaN();
    sum += std::sqrt(var);
  }
  return sum / 3.0;
}

json NumberOrNull(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }

json Vec3Json(const core::Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }

// One odometry message as the node keeps it: the state (with the acceleration estimated when it
// came) and its position standard deviation (NaN: unknown).
struct OdometrySample {
  double t = 0.0;
  core::VehicleState state;
  double position_std_m = std::numeric_limits<double>::quiet_NaN();
};

// A depth message that passed the checks that need nothing else, waiting to be planned.
struct PendingFrame {
  sensor_msgs::ImageConstPtr msg;
  int type = 0;  // CV_16UC1 or CV_32FC1
  scheduler::PlannerSession::Clock::time_point arrival;
};

class Node {
 public:
  using Clock = scheduler::PlannerSession::Clock;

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
    int depth_queue = 30, odometry_queue = 200;
    pnh.param("depth_queue_size", depth_queue, depth_queue);
    pnh.param("odometry_queue_size", odometry_queue, odometry_queue);
    pnh.param("max_odometry_age_s", max_odometry_age_s_, 3.0 * period_s_);
    pnh.param("max_depth_delay_s", max_depth_delay_s_, max_depth_delay_s_);
    pnh.param("depth_timeout_s", depth_timeout_s_, depth_timeout_s_);
    if (!(std::isfinite(depth_scale_m_) && depth_scale_m_ > 0.0))
      throw tools::UsageError("~depth_scale_m: must be a finite number > 0");
    if (!(std::isfinite(period_s_) && period_s_ > 0.0)) throw tools::UsageError("~period_s: must be a finite number > 0");
    if (!(std::isfinite(tau_s) && tau_s >= 0.0))
      throw tools::UsageError("~acceleration_tau_s: must be a finite number >= 0");
    if (markers_max_candidates_ < 0) throw tools::UsageError("~markers_max_candidates: must be >= 0");
    if (depth_queue < 1) throw tools::UsageError("~depth_queue_size: must be >= 1");
    if (odometry_queue < 1) throw tools::UsageError("~odometry_queue_size: must be >= 1");
    if (!(std::isfinite(max_odometry_age_s_) && max_odometry_age_s_ >= 0.0))
      throw tools::UsageError("~max_odometry_age_s: must be a finite number >= 0");
    if (!(std::isfinite(max_depth_delay_s_) && max_depth_delay_s_ >= 0.0))
      throw tools::UsageError("~max_depth_delay_s: must be a finite number >= 0");
    if (!(std::isfinite(depth_timeout_s_) && depth_timeout_s_ > 0.0))
      throw tools::UsageError("~depth_timeout_s: must be a finite number > 0");
    // The odometry kept: enough for any frame that is not dropped as behind_odometry, and a
    // second at least.
    odometry_keep_s_ = std::max(1.0, 2.0 * (max_depth_delay_s_ + max_odometry_age_s_));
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
    subs_.push_back(nh.subscribe("odometry", odometry_queue, &Node::OnOdometry, this));
    subs_.push_back(nh.subscribe("landmarks", 1, &Node::OnLandmarks, this));
    subs_.push_back(nh.subscribe("landmarks_cloud", 1, &Node::OnLandmarksCloud, this));
    subs_.push_back(nh.subscribe("goal", 1, &Node::OnGoal, this));
    subs_.push_back(nh.subscribe("depth", depth_queue, &Node::OnDepth, this));
    started_ = Clock::now();
    depth_timer_ = nh.createSteadyTimer(ros::WallDuration(std::min(0.1, depth_timeout_s_ / 4.0)),
                                        &Node::OnDepthTimer, this);
    ROS_INFO("paplan_ros: backend %s, %s mode, acceleration %s", kernels::ToString(backend_),
             scheduler::DeterministicMode(config_) ? "deterministic" : "budget",
             estimate_acceleration_ ? "from the odometry's twist" : "taken as zero");
  }

  // Plans what came in since the last call (the main loop calls it after each round of
  // callbacks): every frame that no frame received after it overtakes, in the order received;
  // the others are dropped as late.
  void PlanPending() {
    if (pending_.empty()) return;
    std::vector<PendingFrame> batch;
    batch.swap(pending_);
    std::vector<bool> late(batch.size(), false);
    double newest_after = -std::numeric_limits<double>::infinity();
    for (std::size_t i = batch.size(); i-- > 0;) {
      const double t = batch[i].msg->header.stamp.toSec();
      late[i] = newest_after > t;
      newest_after = std::max(newest_after, t);
    }
    pending_count_ = static_cast<long long>(batch.size());
    for (std::size_t i = 0; i < batch.size(); ++i) {
      if (!late[i]) continue;
      --pending_count_;
      Drop("late", "depth frame at " + Seconds(batch[i].msg->header.stamp.toSec()) +
                       " dropped: a newer frame came while the node was planning");
    }
    std::vector<PendingFrame> waiting;
    for (std::size_t i = 0; i < batch.size(); ++i) {
      if (late[i]) continue;
      if (AwaitsOdometry(batch[i])) {
        waiting.push_back(std::move(batch[i]));
        continue;
      }
      --pending_count_;
      PlanFrame(batch[i]);
    }
    pending_ = std::move(waiting);
    pending_count_ = static_cast<long long>(pending_.size());
  }

 private:
  static std::string Seconds(double t) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.3f s", t);
    return buf;
  }

  // A warning of kind key: logged when it is the first of its kind or 2 s after the last one
  // logged; the others are counted in the next one's "n so far".
  void Warn(const std::string& key, const std::string& what, long long so_far = 0) {
    const auto now = Clock::now();
    auto it = last_warned_.find(key);
    if (it != last_warned_.end() && now - it->second < std::chrono::seconds(2)) return;
    last_warned_[key] = now;
    if (so_far > 1)
      ROS_WARN("paplan_ros: %s (%lld so far)", what.c_str(), so_far);
    else
      ROS_WARN("paplan_ros: %s", what.c_str());
  }

  void Reject(const char* topic, const std::string& why) {
    ++rejected_;
    ++rejected_by_[topic];
    if (std::strcmp(topic, "depth") == 0) ++frames_rejected_;
    ROS_ERROR("paplan_ros: %s: %s; message skipped", topic, why.c_str());
  }

  // A depth frame not planned, for reason (a dropped_reasons key); logged as a warning.
  void Drop(const char* reason, const std::string& what) {
    ++dropped_;
    const long long n = ++dropped_by_[reason];
    Warn(std::string("dropped ") + reason, what + " (" + reason + ")", n);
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
    OdometrySample s;
    core::VehicleState& st = s.state;
    st.p = pos;
    st.R_WB = quat.normalized().toRotationMatrix();
    // REP 105: the twist is in child_frame_id, the body frame; VINS-Fusion names the world there.
    const std::string child = FrameName(m.child_frame_id), parent = FrameName(m.header.frame_id);
    const bool twist_in_world = !child.empty() && child == parent;
    st.v = twist_in_world ? twist : core::Vec3(st.R_WB * twist);
    body_frame_ = twist_in_world ? std::string() : child;
    s.t = m.header.stamp.toSec();
    const core::Vec3 a = acceleration_->Update(s.t, st.v);
    st.a = estimate_acceleration_ ? a : core::Vec3::Zero();
    s.position_std_m = PositionStd(m.pose.covariance);
    // In stamp order; a message with the stamp of one kept replaces it.
    auto it = std::lower_bound(odometry_.begin(), odometry_.end(), s.t,
                               [](const OdometrySample& o, double t) { return o.t < t; });
    if (it != odometry_.end() && it->t == s.t)
      *it = s;
    else
      odometry_.insert(it, s);
    while (odometry_.size() > 1 &&
           (odometry_.back().t - odometry_.front().t > odometry_keep_s_ || odometry_.size() > kMaxOdometry))
      odometry_.pop_front();
  }

  // A frame newer than the newest odometry waits for the odometry to catch up: the latest
  // message at or before its stamp is known only once one at or after the stamp has come (the
  // two topics are separate connections, and under load the odometry can come second). It waits
  // while the odometry is not yet stale at the frame's stamp, and for at most
  // ~max_odometry_age_s after the frame came; then it is planned with what there is.
  bool AwaitsOdometry(const PendingFrame& pf) const {
    if (odometry_.empty()) return false;
    const double t = pf.msg->header.stamp.toSec(), newest = odometry_.back().t;
    if (newest >= t || t - newest > max_odometry_age_s_) return false;
    return std::chrono::duration<double>(Clock::now() - pf.arrival).count() < max_odometry_age_s_;
  }

  // The odometry at time t: the latest message at or before it (nullptr: none kept).
  const OdometrySample* OdometryAt(double t) const {
    auto it = std::upper_bound(odometry_.begin(), odometry_.end(), t,
                               [](double t, const OdometrySample& o) { return t < o.t; });
    if (it == odometry_.begin()) return nullptr;
    return &*std::prev(it);
  }

  void OnLandmarks(const sensor_msgs::PointCloud2& m) {
    auto parsed = ParseCloud2(m);
    if (!parsed.ok()) return Reject("landmarks", parsed.status().message());
    KeepLandmarks("landmarks", m.header, std::move(*parsed));
  }

  void OnLandmarksCloud(const sensor_msgs::PointCloud& m) {
    auto parsed = ParseCloud1(m);
    if (!parsed.ok()) return Reject("landmarks_cloud", parsed.status().message());
    KeepLandmarks("landmarks_cloud", m.header, std::move(*parsed));
  }

  // The features of the frames that follow, in the world: a cloud in the odometry's body frame
  // (its child_frame_id, e.g. ROVIO's IMU frame) is moved there with the odometry pose at the
  // cloud's stamp (the latest one for a cloud without a stamp or older than all kept),
  // x_W = R_WB x_B + p and Σ_W = R_WB Σ_B R_WBᵀ.
  void KeepLandmarks(const char* topic, const std_msgs::Header& header, Landmarks l) {
    const std::string frame = FrameName(header.frame_id);
    if (!frame.empty() && frame == body_frame_) {
      if (odometry_.empty()) return Reject(topic, "in the body frame \"" + frame + "\" before any odometry");
      const OdometrySample* at = header.stamp.isZero() ? nullptr : OdometryAt(header.stamp.toSec());
      const core::VehicleState& pose = (at ? *at : odometry_.back()).state;
      const core::Mat3& R = pose.R_WB;
      for (core::Vec3& f : l.features) f = R * f + pose.p;
      for (core::Mat3& C : l.covariances) C = R * C * R.transpose();
    }
    landmarks_ = std::move(l);
  }

  void OnGoal(const geometry_msgs::PoseStamped& m) {
    const core::Vec3 g(m.pose.position.x, m.pose.position.y, m.pose.position.z);
    if (!Finite(g)) return Reject("goal", "non-finite position");
    goal_ = g;
  }

  // A depth message: checked (what needs nothing else) and kept for PlanPending.
  void OnDepth(const sensor_msgs::ImageConstPtr& msg) {
    const auto arrival = Clock::now();
    ++frames_received_;
    if (depth_timed_out_) {
      ROS_WARN("paplan_ros: depth frames again, after %.2f s without%s",
               std::chrono::duration<double>(arrival - last_depth_arrival_.value_or(started_)).count(),
               last_depth_arrival_ ? "" : " (since the node started)");
      depth_timed_out_ = false;
    }
    last_depth_arrival_ = arrival;
    const sensor_msgs::Image& m = *msg;
    PendingFrame f;
    f.msg = msg;
    f.arrival = arrival;
    std::size_t bpp = 0;
    if (m.encoding == "16UC1" || m.encoding == "mono16") {
      f.type = CV_16UC1;
      bpp = 2;
    } else if (m.encoding == "32FC1") {
      f.type = CV_32FC1;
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
    pending_.push_back(std::move(f));
  }

  // No depth for depth_timeout_s: a warning, saying where the last trajectory published ends.
  void OnDepthTimer(const ros::SteadyTimerEvent&) {
    const auto now = Clock::now();
    const double since = std::chrono::duration<double>(now - last_depth_arrival_.value_or(started_)).count();
    if (since <= depth_timeout_s_) return;
    const bool first = !depth_timed_out_;
    if (!first && now - last_timeout_warning_ < std::chrono::seconds(5)) return;
    last_timeout_warning_ = now;
    std::string where = "no trajectory published yet";
    if (last_end_) {
      char buf[200];
      std::snprintf(buf, sizeof buf, "the last trajectory published (frame at %.3f s) ends at rest at (%.2f, %.2f, %.2f) "
                    "at %.3f s", last_end_->frame_t, last_end_->p.x(), last_end_->p.y(), last_end_->p.z(),
                    last_end_->t);
      where = buf;
    }
    if (first) {
      depth_timed_out_ = true;
      if (last_depth_arrival_) ++depth_timeouts_;  // the depth stopped (not: has not started)
    }
    ROS_WARN("paplan_ros: no depth frame for %.2f s (~depth_timeout_s %.2f)%s; %s", since, depth_timeout_s_,
             last_depth_arrival_ ? "" : " since the node started", where.c_str());
  }

  // The state the incumbent puts the vehicle in at time t (its end, at rest, after it ends),
  // with the attitude R_WB.
  core::VehicleState PlannedState(const scheduler::Incumbent& inc, double t, const core::Mat3& R_WB) const {
    const core::Trajectory traj = inc.trajectory();
    const double s = std::clamp(t - inc.t_start, 0.0, inc.choice.T);
    core::VehicleState st;
    st.p = traj.Position(s);
    st.v = traj.Velocity(s);
    st.a = traj.Acceleration(s);
    st.R_WB = R_WB;
    return st;
  }

  void PlanFrame(const PendingFrame& pf) {
    const sensor_msgs::Image& m = *pf.msg;
    const double t = m.header.stamp.toSec();
    if (!camera_ || odometry_.empty() || !goal_) {
      Drop("waiting_for_inputs", "depth frame at " + Seconds(t) +
                                     " dropped: waiting for camera_info, odometry and goal");
      return;
    }
    if (static_cast<int>(m.width) != camera_->width || static_cast<int>(m.height) != camera_->height)
      return Reject("depth", std::to_string(m.width) + "x" + std::to_string(m.height) +
                                 " does not match camera_info " + std::to_string(camera_->width) + "x" +
                                 std::to_string(camera_->height));
    const double newest = odometry_.back().t;
    if (newest - t > max_depth_delay_s_) {
      char buf[200];
      std::snprintf(buf, sizeof buf, "depth frame at %.3f s dropped: %.3f s older than the newest odometry "
                    "(~max_depth_delay_s %.3f)", t, newest - t, max_depth_delay_s_);
      Drop("behind_odometry", buf);
      return;
    }
    const OdometrySample* odo = OdometryAt(t);
    if (!odo) {
      Drop("no_odometry", "depth frame at " + Seconds(t) + " dropped: no odometry at or before it (the first is at " +
                              Seconds(odometry_.front().t) + ")");
      return;
    }

    const cv::Mat mat(static_cast<int>(m.height), static_cast<int>(m.width), pf.type,
                      const_cast<std::uint8_t*>(m.data.data()), m.step);
    auto depth = core::DepthImage::FromMat(mat, depth_scale_m_, config_.depth);
    if (!depth.ok()) return Reject("depth", depth.status().message());
    scheduler::FrameData frame;
    frame.camera = *camera_;
    frame.state = odo->state;
    frame.position_std_m = odo->position_std_m;
    const double odometry_age = t - odo->t;
    const bool stale = odometry_age > max_odometry_age_s_;
    if (stale) {
      // The estimator is lost: hold, from where the plan puts the vehicle (the stale odometry is
      // not where it is).
      frame.vio_lost = true;
      if (session_->incumbent()) frame.state = PlannedState(*session_->incumbent(), t, odo->state.R_WB);
    }
    frame.yaw = core::YawOfAttitude(frame.state.R_WB);  // SPEC §3's ψ
    frame.goal = *goal_;
    frame.features = landmarks_.features;
    frame.feature_ids = landmarks_.ids;
    frame.feature_covariances = landmarks_.covariances;
    // The candidates are recorded only for rviz: it costs memory and time per candidate.
    const bool build_markers = markers_ && markers_pub_.getNumSubscribers() > 0;
    frame.record_candidates = build_markers;
    // The session plans its k-th frame with FrameSeed(planner.seed, k), as `paplan run` does.
    // A stamp not after the last planned frame's: the session rejects the frame (kRejected).
    const auto step = session_->Step(frame, *depth, t, pf.arrival);
    if (!step.ok()) return Reject("depth", step.status().message());
    if (step->status == scheduler::StepStatus::kRejected) {
      RejectFrame(*step, !last_t_ ? "session" : t == *last_t_ ? "duplicate" : t < *last_t_ ? "out_of_order" : "session",
                  t);
      return;
    }
    last_t_ = t;
    ++frames_planned_;
    if (stale) {
      char buf[240];
      std::snprintf(buf, sizeof buf, "depth frame at %.3f s: its odometry (%.3f s) is %.3f s old (~max_odometry_age_s "
                    "%.3f): stale odometry, the estimator is taken as lost; holding", t, odo->t, odometry_age,
                    max_odometry_age_s_);
      Warn("stale_odometry", buf, ++stale_odometry_);
    }
    const scheduler::FrameFaults& faults = step->faults;
    if (faults.off_track) {
      char buf[320];
      std::snprintf(buf, sizeof buf, "frame at %.3f s: the state is %.3f m, %.3f m/s off the trajectory flown "
                    "(~planner/off_track_m %.3f, off_track_mps %.3f): %s", t, faults.track_error_m,
                    faults.track_error_mps, config_.off_track_m, config_.off_track_mps,
                    step->switched ? "re-planned from it" : "nothing clears from it; the cleared trajectory stays");
      Warn("off_track", buf, ++off_track_);
    }
    if (faults.gap) Warn("gap", "frame at " + Seconds(t) + ": " + Seconds(faults.gap_s) + " after the last planned one");
    if (faults.depth_blind) Warn("depth_blind", "frame at " + Seconds(t) + ": too few valid depth pixels (blind)");
    if (step->status == scheduler::StepStatus::kHolding && !frame.vio_lost)
      Warn("holding", "frame at " + Seconds(t) + ": the estimator is lost (position std over ~planner/vio_max_std_m); "
                                                 "holding");

    std::optional<trajectory_msgs::MultiDOFJointTrajectory> published;
    if (session_->incumbent()) published = Publish(*session_->incumbent(), frame.goal, m.header.stamp, t);
    if (build_markers) PublishMarkers(*step, frame, m.header.stamp, published ? &*published : nullptr);

    json out = CountersJson(*step, t);
    // The state the frame was planned from (odometry with the estimated acceleration), so that
    // a log or a test can replay the frame through `paplan run` or Python.
    json rows = json::array();
    for (int r = 0; r < 3; ++r) rows.push_back({frame.state.R_WB(r, 0), frame.state.R_WB(r, 1), frame.state.R_WB(r, 2)});
    out["state"] = {{"p", Vec3Json(frame.state.p)}, {"v", Vec3Json(frame.state.v)}, {"a", Vec3Json(frame.state.a)},
                    {"R_WB", rows}};
    out["odometry"] = {{"stamp", odo->t}, {"age_s", odometry_age}, {"position_std_m", NumberOrNull(odo->position_std_m)}};
    if (published && !published->points.empty()) {
      const auto& first = published->points.front();
      const auto& last = published->points.back();
      const core::Vec3 p0(first.transforms[0].translation.x, first.transforms[0].translation.y,
                          first.transforms[0].translation.z);
      const core::Vec3 v0(first.velocities[0].linear.x, first.velocities[0].linear.y, first.velocities[0].linear.z);
      const core::Vec3 v_end(last.velocities[0].linear.x, last.velocities[0].linear.y, last.velocities[0].linear.z);
      const double e_p = (p0 - frame.state.p).norm(), e_v = (v0 - frame.state.v).norm();
      out["published"] = {{"points", published->points.size()},
                          {"start_error_m", e_p},
                          {"start_error_mps", e_v},
                          {"end_speed_mps", v_end.norm()}};
      // The session re-plans a state off track, so this is the contract, not a tolerance
      // (but for a state that nothing clears from, which keeps the cleared trajectory).
      if (!frame.vio_lost && (e_p > config_.off_track_m + 1e-6 || e_v > config_.off_track_mps + 1e-6)) {
        char buf[240];
        std::snprintf(buf, sizeof buf, "frame at %.3f s: the trajectory published starts %.3f m, %.3f m/s from the "
                      "state (over ~planner/off_track_m %.3f, off_track_mps %.3f)", t, e_p, e_v, config_.off_track_m,
                      config_.off_track_mps);
        Warn("start_error", buf);
      }
    } else {
      out["published"] = nullptr;
    }
    out["landmarks"] = frame.features.size();
    out["landmarks_with_id"] = frame.feature_ids.size();
    out["landmarks_with_covariance"] = frame.feature_covariances.size();
    out["candidates_recorded"] = step->frame.candidates.size();
    out["markers_published"] = markers_published_;
    std_msgs::String s;
    s.data = out.dump();
    counters_pub_.publish(s);
  }

  // A frame the session rejected (kind: "out_of_order" or "duplicate" for its stamp, "session"
  // for another reason it gives): counted, warned, and its counters line published.
  void RejectFrame(const scheduler::StepResult& r, const char* kind, double t) {
    ++rejected_;
    ++frames_rejected_;
    const long long n = ++rejected_by_[kind];
    Warn(std::string("rejected ") + kind, "depth frame at " + Seconds(t) + " rejected (" + kind + "): " +
                                              r.faults.reject_reason + "; not planned", n);
    json out = CountersJson(r, t);
    out["state"] = nullptr;
    out["odometry"] = nullptr;
    out["published"] = nullptr;
    out["landmarks"] = 0;
    out["landmarks_with_id"] = 0;
    out["landmarks_with_covariance"] = 0;
    out["candidates_recorded"] = 0;
    out["markers_published"] = markers_published_;
    std_msgs::String s;
    s.data = out.dump();
    counters_pub_.publish(s);
  }

  // The counters line's step and the node's counts.
  json CountersJson(const scheduler::StepResult& r, double t) const {
    json out = tools::StepJson(r, session_->incumbent(), t, backend_);
    out["dropped"] = dropped_;
    out["rejected"] = rejected_;
    json dropped_reasons = json::object(), rejected_reasons = json::object();
    for (const char* k : {"late", "behind_odometry", "no_odometry", "waiting_for_inputs"}) dropped_reasons[k] = 0;
    for (const auto& kv : dropped_by_) dropped_reasons[kv.first] = kv.second;
    for (const char* k : {"out_of_order", "duplicate"}) rejected_reasons[k] = 0;
    for (const auto& kv : rejected_by_) rejected_reasons[kv.first] = kv.second;
    out["dropped_reasons"] = std::move(dropped_reasons);
    out["rejected_reasons"] = std::move(rejected_reasons);
    out["depth_frames"] = {{"received", frames_received_},
                           {"planned", frames_planned_},
                           {"dropped", dropped_},
                           {"rejected", frames_rejected_},
                           {"pending", pending_count_}};
    out["stale_odometry"] = stale_odometry_;
    out["depth_timeouts"] = depth_timeouts_;
    return out;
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

  // The incumbent from time t on, at 100 Hz, and its end (at rest) as the last point (only that
  // when it ended before t); returns what it published.
  trajectory_msgs::MultiDOFJointTrajectory Publish(const scheduler::Incumbent& inc, const core::Vec3& goal,
                                                   const ros::Time& stamp, double t) {
    constexpr double kDt = 0.01;
    const core::Trajectory traj = inc.trajectory();
    const core::YawProfile yaw(traj, session_->config().yaw_policy(goal), inc.choice.yaw0, inc.choice.yaw_end);
    trajectory_msgs::MultiDOFJointTrajectory jt;
    nav_msgs::Path path;
    jt.header.stamp = path.header.stamp = stamp;
    jt.header.frame_id = path.header.frame_id = frame_id_;
    jt.joint_names.push_back("base_link");
    const double s0 = std::clamp(t - inc.t_start, 0.0, inc.choice.T);
    const auto add = [&](double s) {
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
      pt.time_from_start = ros::Duration(s - s0);
      jt.points.push_back(pt);
      geometry_msgs::PoseStamped ps;
      ps.header = path.header;
      ps.header.stamp = stamp + ros::Duration(s - s0);
      ps.pose.position.x = p.x();
      ps.pose.position.y = p.y();
      ps.pose.position.z = p.z();
      ps.pose.orientation = geometry_msgs::Quaternion();
      ps.pose.orientation.w = tf.rotation.w;
      ps.pose.orientation.z = tf.rotation.z;
      path.poses.push_back(ps);
    };
    double last = s0;
    for (int k = 0; s0 + k * kDt <= inc.choice.T + 1e-9; ++k) add(last = s0 + k * kDt);
    if (last < inc.choice.T - 1e-6) add(inc.choice.T);  // the end, at rest
    trajectory_pub_.publish(jt);
    path_pub_.publish(path);
    last_end_ = TrajectoryEnd{t, t + (inc.choice.T - s0), traj.Position(inc.choice.T)};
    return jt;
  }

  static constexpr std::size_t kMaxOdometry = 10000;

  core::PlannerConfig config_;
  json camera_params_;
  double depth_scale_m_ = 1e-3, period_s_ = core::kFramePeriodS;
  double max_odometry_age_s_ = 3.0 * core::kFramePeriodS, max_depth_delay_s_ = 0.25, depth_timeout_s_ = 0.5, odometry_keep_s_ = 1.0;
  bool estimate_acceleration_ = true;
  std::optional<AccelerationEstimate> acceleration_;
  std::string frame_id_;
  kernels::Backend backend_ = kernels::Backend::kScalar;
  std::unique_ptr<scheduler::PlannerSession> session_;
  std::optional<core::Camera> camera_;
  std::deque<OdometrySample> odometry_;  // by stamp, the last odometry_keep_s_
  std::optional<core::Vec3> goal_;
  Landmarks landmarks_;
  std::string body_frame_;  // the odometry's child_frame_id, when its twist is in the body frame
  bool markers_ = true;
  int markers_max_candidates_ = 200;
  long long markers_published_ = 0;
  std::optional<double> last_t_;  // the last planned frame's stamp
  std::vector<PendingFrame> pending_;
  // Counts (counters' keys).
  long long dropped_ = 0, rejected_ = 0;
  std::map<std::string, long long> dropped_by_, rejected_by_;
  long long frames_received_ = 0, frames_planned_ = 0, frames_rejected_ = 0, pending_count_ = 0;
  long long stale_odometry_ = 0, depth_timeouts_ = 0, off_track_ = 0;
  std::map<std::string, Clock::time_point> last_warned_;
  // The depth timer.
  Clock::time_point started_, last_timeout_warning_;
  std::optional<Clock::time_point> last_depth_arrival_;
  bool depth_timed_out_ = false;
  struct TrajectoryEnd {
    double frame_t, t;  // the frame it was published for, and when it ends (s)
    core::Vec3 p;       // where it ends, at rest
  };
  std::optional<TrajectoryEnd> last_end_;
  ros::SteadyTimer depth_timer_;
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
    // ros::spin, with the frames that came in planned after each round of callbacks (so that a
    // callback only keeps a frame, and the odometry that came with it is in before it is planned).
    ros::CallbackQueue& queue = *ros::getGlobalCallbackQueue();
    while (ros::ok()) {
      queue.callAvailable(ros::WallDuration(0.1));
      node.PlanPending();
    }
  } catch (const paplan::tools::UsageError& e) {
    std::fprintf(stderr, "paplan_ros: %s\n", e.what());
    return paplan::tools::kExitBadInput;
  }
  return 0;
}
