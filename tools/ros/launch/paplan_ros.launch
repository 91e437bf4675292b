<!-- paplan_ros: the planner as a ROS 1 node (tools/ros/paplan_ros.cc). Remap the five inputs to
     your drivers' topics; planner settings are the FRAME.json `planner` names
     (docs/configuration.md): the flight profile unless `profile` says paper, and any ~planner/
     parameter over it. The arguments override the settings most often changed per vehicle, e.g.
       roslaunch paplan paplan_ros.launch radius_plan:=0.26 budget_ms:=50
     (ROS_PACKAGE_PATH must hold the package: build/tools/ros, where the build puts package.xml,
     this file and the node; ros_launch_test runs it so). -->
<launch>
  <arg name="profile" default="flight"/>
  <arg name="budget_ms" default="60"/>
  <!-- Empty: the profile's value (docs/configuration.md). -->
  <arg name="k_perc" default=""/>
  <arg name="radius_plan" default=""/>
  <arg name="invalid_depth" default=""/>
  <arg name="threads" default="0"/>
  <arg name="seed" default="0"/>
  <arg name="estimate_acceleration" default="true"/>
  <!-- Faults (tools/ros/paplan_ros.cc, "Frames and faults"): a frame whose odometry is older
       than max_odometry_age_s is planned as the estimator lost (hold: the gentlest verified
       stop); one further than max_depth_delay_s behind the newest odometry is dropped; a
       warning when no depth frame has come for depth_timeout_s. The planner's own bounds are
       ~planner/ parameters (off_track_m, off_track_mps, frame_gap_s, vio_max_std_m). -->
  <arg name="max_odometry_age_s" default="0.2"/>
  <arg name="max_depth_delay_s" default="0.25"/>
  <arg name="depth_timeout_s" default="0.5"/>
  <node name="paplan_ros" pkg="paplan" type="paplan_ros" output="screen" required="true">
    <remap from="depth" to="/camera/depth/image_rect_raw"/>
    <remap from="camera_info" to="/camera/depth/camera_info"/>
    <remap from="odometry" to="/vio/odometry"/>
    <remap from="landmarks" to="/vio/landmarks"/>
    <remap from="goal" to="/goal"/>
    <!-- VINS-Fusion (vins_estimator): its features are a sensor_msgs/PointCloud, its odometry's
         twist is in the world frame (child_frame_id "world"), which the node reads as such.
    <remap from="landmarks_cloud" to="/vins_estimator/point_cloud"/>
    <remap from="odometry" to="/vins_estimator/odometry"/>
    -->
    <!-- OpenVINS (ov_msckf): SLAM features as a PointCloud2 (x, y, z), odometry of the IMU;
         its world frame is "global", so set frame_id to "global" for the outputs and rviz.
    <remap from="landmarks" to="/ov_msckf/points_slam"/>
    <remap from="odometry" to="/ov_msckf/odomimu"/>
    -->
    <param name="backend" value=""/>
    <param name="frame_id" value="world"/>
    <param name="depth_scale_m" value="0.001"/>
    <param name="period_s" value="0.0667"/>
    <param name="estimate_acceleration" value="$(arg estimate_acceleration)"/>
    <param name="acceleration_tau_s" value="0.1"/>
    <param name="markers" value="true"/>
    <param name="markers_max_candidates" value="200"/>
    <param name="depth_queue_size" value="30"/>
    <param name="odometry_queue_size" value="200"/>
    <param name="max_odometry_age_s" value="$(arg max_odometry_age_s)"/>
    <param name="max_depth_delay_s" value="$(arg max_depth_delay_s)"/>
    <param name="depth_timeout_s" value="$(arg depth_timeout_s)"/>
    <param name="planner/profile" value="$(arg profile)"/>
    <param name="planner/budget_ms" value="$(arg budget_ms)"/>
    <param name="planner/k_perc" value="$(arg k_perc)" unless="$(eval arg('k_perc') == '')"/>
    <param name="planner/radius_plan" value="$(arg radius_plan)" unless="$(eval arg('radius_plan') == '')"/>
    <param name="planner/invalid_depth" value="$(arg invalid_depth)" unless="$(eval arg('invalid_depth') == '')"/>
    <param name="planner/threads" value="$(arg threads)"/>
    <param name="planner/seed" value="$(arg seed)"/>
    <rosparam param="camera">
      exposure_s: 0.008
      sigma_px: 3
    </rosparam>
  </node>
  <!-- rviz with the node's markers and path (launch/paplan.rviz, fixed frame "world"):
  <node name="rviz" pkg="rviz" type="rviz" args="-d $(find paplan)/launch/paplan.rviz"/>
  -->
</launch>
