# The closed-loop simulator (docs/simulator.md): worlds, sensors, the VIO model, the vehicle,
# the closed-loop driver and its reports. Its headers are in include/sim/, included as
# "sim/<name>.h"; only that folder is on its users' include path.

# The figures' script (sim/figures.h) is compiled in, so that an installed paplan draws its
# figures without a source tree; editing plot_run.py re-runs this configure step.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/plot_run.py PAPLAN_PLOT_SCRIPT)
if(PAPLAN_PLOT_SCRIPT MATCHES "\\)PLOT_PY\"")
  message(FATAL_ERROR "plot_run.py contains the raw-string delimiter of plot_script.cc.in")
endif()
configure_file(plot_script.cc.in ${CMAKE_CURRENT_BINARY_DIR}/plot_script.cc @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS plot_run.py plot_script.cc.in)

add_library(paplan_sim
  atomic_file.cc
  closed_loop.cc
  depth_camera.cc
  faults.cc
  feature_sensor.cc
  figures.cc
  ${CMAKE_CURRENT_BINARY_DIR}/plot_script.cc
  records.cc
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
  PRIVATE TBB::tbb paplan_warnings)
