<!-- paplan_ros: the planner as a ROS 1 node (tools/ros/paplan_ros.cc). Remap the five inputs to
     your drivers' topics; planner settings are the FRAME.json `planner` names (SPEC §10). -->
<launch>
  <node name="paplan_ros" pkg="paplan" type="paplan_ros" launch-prefix="" output="screen">
    <remap from="depth" to="/camera/depth/image_rect_raw"/>
    <remap from="camera_info" to="/camera/depth/camera_info"/>
    <remap from="odometry" to="/vio/odometry"/>
    <remap from="landmarks" to="/vio/landmarks"/>
    <remap from="goal" to="/goal"/>
    <param name="backend" value=""/>
    <param name="frame_id" value="world"/>
    <param name="depth_scale_m" value="0.001"/>
    <param name="period_s" value="0.0667"/>
    <rosparam param="planner">
      budget_ms: 60
      k_perc: 100
      radius_plan: 0.46
      invalid_depth: max_range
    </rosparam>
    <rosparam param="camera">
      exposure_s: 0.008
      sigma_px: 3
    </rosparam>
  </node>
</launch>
