// paplan_ros: the planner as a ROS 1 node (roscpp), one scheduler::PlannerSession across frames.
//
// Subscribes (all in the world frame of the estimator, except the depth image):
//   depth        sensor_msgs/Image, 16UC1 (millimetres, times ~depth_scale_m) or 32FC1 (metres)
//   camera_info  sensor_msgs/CameraInfo: fx, fy, cx, cy (K), width, height of the depth camera
//   odometry     nav_msgs/Odometry: pose (p, q_WB) in the world, twist in the body frame
//                (child_frame_id, as REP 105 says). Odometry carries no acceleration: the node
//                estimates it (see AccelerationEstimate below)
//   landmarks    sensor_msgs/PointCloud2 (x, y, z float32): the VIO's features, world frame
//   goal         geometry_msgs/PoseStamped: its position
// Publishes, after every planned frame:
//   trajectory   trajectory_msgs/MultiDOFJointTrajectory: the trajectory being flown (the
//                incumbent), from the frame's capture time, sampled at 100 Hz (position,
//                velocity, acceleration; the rotation is the planned yaw ψ about z, SPEC §3 and
//                core/yaw_policy.h, with ψ̇ as the angular velocity's z)
//   path         nav_msgs/Path: the same positions
//   counters     std_msgs/String: one `paplan run` output line (JSON, tools/cli_common.h
//                StepJson) plus "dropped" and "rejected" (the node's counts so far)
// Parameters (private): ~planner/<name> with the FRAME.json `planner` names (k_perc, budget_ms,
// candidates, radius_plan, ...; SPEC §10 defaults), ~camera/<name> for the camera fields that
// CameraInfo does not carry (exposure_s, sigma_px, R_BC, t_BC, z_min, z_max), ~depth_scale_m
// (1e-3), ~backend ("" = fastest), ~frame_id ("world"), ~period_s (1/15: the frame period),
// ~estimate_acceleration (true; false: the acceleration is taken as zero), ~acceleration_tau_s
// (0.1: the time constant of its low-pass filter, s; 0: the raw difference).
// A bad parameter ends the node with one line naming it (e.g. "~planner.radius_plan: ...").
// A bad message (wrong encoding, a size that does not match its header, non-finite odometry)
// is logged and skipped ("rejected"); a depth frame older than the odometry by more than one
// period is dropped ("dropped"): the state it would be planned from is not its own.
#include <ros/ros.h>

#include <geometry_msgs/PoseStamped.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <std_msgs/String.h>
#include <trajectory_msgs/MultiDOFJointTrajectory.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "cli_common.h"
#include "paplan/core/config.h"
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

class Node {
 public:
  Node(ros::NodeHandle& nh, ros::NodeHandle& pnh) {
    const json planner = ParamObject(pnh, "planner");
    config_ = tools::ValueOrThrow(core::ParsePlannerConfig(planner, "~planner"));
    camera_params_ = ParamObject(pnh, "camera");
    pnh.param("depth_scale_m", depth_scale_m_, 1e-3);
    pnh.param("frame_id", frame_id_, std::string("world"));
    pnh.param("period_s", period_s_, 1.0 / 15.0);
    pnh.param("estimate_acceleration", estimate_acceleration_, true);
    double tau_s = 0.1;
    pnh.param("acceleration_tau_s", tau_s, tau_s);
    std::string backend;
    pnh.param("backend", backend, std::string());
    if (!(std::isfinite(depth_scale_m_) && depth_scale_m_ > 0.0))
      throw tools::UsageError("~depth_scale_m: must be a finite number > 0");
    if (!(std::isfinite(period_s_) && period_s_ > 0.0)) throw tools::UsageError("~period_s: must be a finite number > 0");
    if (!(std::isfinite(tau_s) && tau_s >= 0.0))
      throw tools::UsageError("~acceleration_tau_s: must be a finite number >= 0");
    acceleration_.emplace(tau_s);
    backend_ = tools::ResolveBackend(backend);
    session_ = std::make_unique<scheduler::PlannerSession>(config_, backend_);

    trajectory_pub_ = nh.advertise<trajectory_msgs::MultiDOFJointTrajectory>("trajectory", 1);
    path_pub_ = nh.advertise<nav_msgs::Path>("path", 1);
    counters_pub_ = nh.advertise<std_msgs::String>("counters", 10);
    subs_.push_back(nh.subscribe("camera_info", 1, &Node::OnCameraInfo, this));
    subs_.push_back(nh.subscribe("odometry", 10, &Node::OnOdometry, this));
    subs_.push_back(nh.subscribe("landmarks", 1, &Node::OnLandmarks, this));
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
    const core::Vec3 pos(p.x, p.y, p.z), v_B(v.x, v.y, v.z);
    const Eigen::Quaterniond quat(q.w, q.x, q.y, q.z);
    if (!Finite(pos) || !Finite(v_B) || !quat.coeffs().allFinite())
      return Reject("odometry", "non-finite pose or twist");
    if (!(quat.norm() > 1e-6)) return Reject("odometry", "zero quaternion");
    core::VehicleState st;
    st.p = pos;
    st.R_WB = quat.normalized().toRotationMatrix();
    st.v = st.R_WB * v_B;  // the twist is in the body frame
    const double t = m.header.stamp.toSec();
    const core::Vec3 a = acceleration_->Update(t, st.v);
    st.a = estimate_acceleration_ ? a : core::Vec3::Zero();
    state_ = st;
    odometry_stamp_ = t;
  }

  void OnLandmarks(const sensor_msgs::PointCloud2& m) {
    if (static_cast<std::size_t>(m.row_step) * m.height != m.data.size() ||
        static_cast<std::size_t>(m.point_step) * m.width > m.row_step)
      return Reject("landmarks", "data size " + std::to_string(m.data.size()) + " does not match the header");
    bool has_xyz = true;
    for (const char* f : {"x", "y", "z"})
      has_xyz = has_xyz && std::any_of(m.fields.begin(), m.fields.end(), [&](const sensor_msgs::PointField& pf) {
                  return pf.name == f && pf.datatype == sensor_msgs::PointField::FLOAT32;
                });
    if (!has_xyz) return Reject("landmarks", "needs float32 fields x, y, z");
    std::vector<core::Vec3> features;
    for (sensor_msgs::PointCloud2ConstIterator<float> x(m, "x"), y(m, "y"), z(m, "z"); x != x.end(); ++x, ++y, ++z) {
      const core::Vec3 f(*x, *y, *z);
      if (Finite(f)) features.push_back(f);
    }
    features_ = std::move(features);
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
    frame.features = features_;
    session_->config().seed = scheduler::StreamSeed(config_.seed, frames_++);
    const auto step = session_->Step(frame, *depth, t, arrival);
    if (!step.ok()) return Reject("depth", step.status().message());
    last_t_ = t;

    json out = tools::StepJson(*step, session_->incumbent(), t, backend_);
    out["dropped"] = dropped_;
    out["rejected"] = rejected_;
    std_msgs::String s;
    s.data = out.dump();
    counters_pub_.publish(s);
    if (session_->incumbent()) Publish(*session_->incumbent(), frame.goal, m.header.stamp, t);
  }

  // The incumbent from time t on, at 100 Hz.
  void Publish(const scheduler::Incumbent& inc, const core::Vec3& goal, const ros::Time& stamp, double t) {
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
  }

  core::PlannerConfig config_;
  json camera_params_;
  double depth_scale_m_ = 1e-3, period_s_ = 1.0 / 15.0;
  bool estimate_acceleration_ = true;
  std::optional<AccelerationEstimate> acceleration_;
  std::string frame_id_;
  kernels::Backend backend_ = kernels::Backend::kScalar;
  std::unique_ptr<scheduler::PlannerSession> session_;
  std::optional<core::Camera> camera_;
  std::optional<core::VehicleState> state_;
  std::optional<core::Vec3> goal_;
  std::vector<core::Vec3> features_;
  double odometry_stamp_ = -1e300;
  std::optional<double> last_t_;
  std::uint64_t frames_ = 0;
  long long dropped_ = 0, rejected_ = 0;
  ros::Publisher trajectory_pub_, path_pub_, counters_pub_;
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
