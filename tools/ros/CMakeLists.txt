# paplan_ros (paplan_ros.cc): the planner as a ROS 1 node, built when roscpp and the message
# headers are found (Debian 12: libroscpp-dev, libsensor-msgs-dev, libnav-msgs-dev,
# libgeometry-msgs-dev, libtrajectory-msgs-dev, libvisualization-msgs-dev). Debian's roscpp.pc
# requires .pc files that Debian does not ship, so the headers and libraries are found directly.
find_path(PAPLAN_ROS_INCLUDE_DIR ros/ros.h)
find_path(PAPLAN_ROS_MSGS_DIR trajectory_msgs/MultiDOFJointTrajectory.h)
find_path(PAPLAN_ROS_NAV_DIR nav_msgs/Odometry.h)
find_path(PAPLAN_ROS_SENSOR_DIR sensor_msgs/PointCloud.h)
find_path(PAPLAN_ROS_VIS_DIR visualization_msgs/MarkerArray.h)
set(_ros_libs roscpp rosconsole roscpp_serialization rostime xmlrpcpp cpp_common)
set(_ros_found TRUE)
foreach(lib ${_ros_libs})
  find_library(PAPLAN_ROS_${lib} ${lib})
  if(NOT PAPLAN_ROS_${lib})
    set(_ros_found FALSE)
  endif()
  list(APPEND _ros_paths ${PAPLAN_ROS_${lib}})
endforeach()
set(_ros_headers_found FALSE)
if(PAPLAN_ROS_INCLUDE_DIR AND PAPLAN_ROS_MSGS_DIR AND PAPLAN_ROS_NAV_DIR AND PAPLAN_ROS_SENSOR_DIR AND PAPLAN_ROS_VIS_DIR)
  set(_ros_headers_found TRUE)
endif()
if(_ros_found AND _ros_headers_found)
  find_package(Boost COMPONENTS system thread chrono filesystem)
endif()
if(_ros_found AND _ros_headers_found AND Boost_FOUND)
  add_executable(paplan_ros paplan_ros.cc)
  target_include_directories(paplan_ros SYSTEM PRIVATE ${PAPLAN_ROS_INCLUDE_DIR} ${PAPLAN_ROS_MSGS_DIR}
                             ${PAPLAN_ROS_VIS_DIR})
  target_link_libraries(paplan_ros PRIVATE paplan_cli paplan::scheduler opencv_core ${_ros_paths}
                        Boost::system Boost::thread Boost::chrono Boost::filesystem paplan_warnings)
  # The ROS package beside the node (package.xml, launch/), so that roslaunch finds both with
  # ROS_PACKAGE_PATH=${CMAKE_CURRENT_BINARY_DIR} (and rviz its config, launch/paplan.rviz).
  configure_file(package.xml ${CMAKE_CURRENT_BINARY_DIR}/package.xml COPYONLY)
  configure_file(launch/paplan_ros.launch ${CMAKE_CURRENT_BINARY_DIR}/launch/paplan_ros.launch COPYONLY)
  configure_file(launch/paplan.rviz ${CMAKE_CURRENT_BINARY_DIR}/launch/paplan.rviz COPYONLY)
  message(STATUS "paplan: roscpp found, building paplan_ros")
else()
  message(STATUS "paplan: roscpp or the ROS message headers not found, paplan_ros is not built")
endif()
