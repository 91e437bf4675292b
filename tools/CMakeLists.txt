# The closed-loop simulator library (docs/simulator.md).
add_subdirectory(sim)

# What the `paplan` subcommands and the Python module share: the exit-code contract, the JSON
# writers of the plan output, and the simulator's planner.
add_library(paplan_cli STATIC
  cli_common.cc
  sim_planner.cc
)
target_include_directories(paplan_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(paplan_cli PUBLIC paplan::scheduler paplan_sim nlohmann_json::nlohmann_json PRIVATE paplan_warnings)

add_executable(paplan
  paplan_main.cc
  config_command.cc
  cost_command.cc
  plan_command.cc
  run_command.cc
  sim_command.cc
  demo_command.cc
  verify_command.cc
)
target_link_libraries(paplan PRIVATE paplan_cli paplan::scheduler paplan_sim CLI11::CLI11 paplan_warnings)

# The Python module `paplan` (tools/python), built when pybind11 is found. The Debian packages
# (python3-pybind11, python3-numpy) install for the system interpreter, so it is preferred over
# another python3 earlier on PATH.
if(NOT DEFINED PYTHON_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter for the paplan module")
endif()
find_package(pybind11 CONFIG QUIET)
if(pybind11_FOUND)
  set_target_properties(paplan_sim paplan_cli PROPERTIES POSITION_INDEPENDENT_CODE ON)
  add_subdirectory(python)
else()
  message(STATUS "paplan: pybind11 not found, the Python module is not built")
endif()

# The ROS 1 node paplan_ros (tools/ros), built when roscpp is found.
add_subdirectory(ros)
