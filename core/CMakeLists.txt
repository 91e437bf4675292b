# libpng directly for depth PNGs: the header is checked before decoding, and its messages
# become the error instead of stderr lines (depth_image.h).
find_package(PNG REQUIRED)
add_library(paplan_core
  camera.cc
  candidate_batch.cc
  candidate_sampler.cc
  collision_checker.cc
  config.cc
  cost_scenario.cc
  depth_image.cc
  feasibility.cc
  flatness.cc
  frame_candidates.cc
  frame_memory.cc
  frame.cc
  json_reader.cc
  json_text.cc
  polynomial.cc
  planner_options.cc
  planner_options_text.cc
  pyramid_builder.cc
  trajectory.cc
  yaw_policy.cc
)
add_library(paplan::core ALIAS paplan_core)
target_include_directories(paplan_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                              $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(paplan_core
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE opencv_core opencv_imgcodecs PNG::PNG $<BUILD_INTERFACE:paplan_warnings>)
set_target_properties(paplan_core PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME core)

install(TARGETS paplan_core EXPORT paplanTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
