<?xml version="1.0"?>
<!-- The ROS package manifest of paplan_ros, so that roslaunch finds the node and its launch file
     (`roslaunch paplan paplan_ros.launch`): the build copies it, with launch/, beside the node
     in build/tools/ros; put that directory on ROS_PACKAGE_PATH. -->
<package format="2">
  <name>paplan</name>
  <version>0.1.0</version>
  <description>Perception-aware receding-horizon trajectory planner for multicopters on VIO: the paplan_ros node.</description>
  <maintainer email="paplan@example.invalid">paplan</maintainer>
  <license>see the paplan repository</license>
  <depend>roscpp</depend>
  <depend>sensor_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>trajectory_msgs</depend>
  <depend>std_msgs</depend>
  <depend>visualization_msgs</depend>
</package>
