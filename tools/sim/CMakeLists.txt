# The closed-loop simulator (docs/simulator.md): worlds, sensors, the VIO model, the vehicle,
# the closed-loop driver and its reports. Its headers are in include/sim/, included as
# "sim/<name>.h"; only that folder is on its users' include path.
add_library(paplan_sim
  closed_loop.cc
  depth_camera.cc
  feature_sensor.cc
  plot.cc
  report.cc
  sweep.cc
  vehicle.cc
  vio.cc
  world.cc
  worlds.cc
)
add_library(paplan::sim ALIAS paplan_sim)
target_include_directories(paplan_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(paplan_sim
  PUBLIC paplan::kernels embree nlohmann_json::nlohmann_json opencv_core
  PRIVATE TBB::tbb opencv_imgproc opencv_imgcodecs paplan_warnings)
