include(GoogleTest)

add_library(paplan_testing INTERFACE)
target_include_directories(paplan_testing INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(paplan_testing INTERFACE
  PAPLAN_DATA_DIR="${PAPLAN_DATA_DIR}"
  PAPLAN_BINARY="$<TARGET_FILE:paplan>")

# One test binary per source file it covers (STYLE "Tests").
function(paplan_test name)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE paplan::scheduler paplan_testing GTest::gtest GTest::gtest_main paplan_warnings ${ARGN})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

paplan_test(polynomial_test)
paplan_test(trajectory_test)
paplan_test(flatness_test)
paplan_test(feasibility_test)
paplan_test(camera_test)
paplan_test(depth_image_test opencv_core opencv_imgcodecs)
paplan_test(config_test)
paplan_test(candidate_sampler_test)
paplan_test(perception_reference_test)
paplan_test(frame_planner_test)
paplan_test(planner_test)
paplan_test(plan_command_test opencv_core opencv_imgcodecs)
add_dependencies(plan_command_test paplan)
paplan_test(sim_command_test)
add_dependencies(sim_command_test paplan)
paplan_test(paplan_cli_test)
add_dependencies(paplan_cli_test paplan)
# Perception engine and kernels (issue 6).
paplan_test(perception_engine_test hwy::hwy)
paplan_test(cost_command_test)
add_dependencies(cost_command_test paplan)
paplan_test(candidate_batch_test)
paplan_test(pose_covariance_test)
paplan_test(perception_simd_test hwy::hwy)

# The simulator (tools/sim, issue 5).
paplan_test(sim_world_test paplan_sim)
paplan_test(sim_worlds_test paplan_sim)
paplan_test(sim_depth_camera_test paplan_sim opencv_core)
paplan_test(sim_feature_sensor_test paplan_sim)
paplan_test(sim_vio_test paplan_sim opencv_core opencv_calib3d)
paplan_test(sim_vehicle_test paplan_sim)
paplan_test(sim_closed_loop_test paplan_sim)
paplan_test(sim_plot_test paplan_sim opencv_core opencv_imgcodecs)
paplan_test(sim_report_test paplan_sim opencv_core opencv_imgcodecs)
paplan_test(sim_sweep_test paplan_sim opencv_core opencv_imgcodecs)
add_dependencies(sim_sweep_test paplan)
paplan_test(batch_feasibility_test)

# Collision checking: RAPPIDS pyramids verified by Embree (issue 3).
add_library(paplan_rappids_scenes STATIC testing/rappids_scenes.cc)
target_link_libraries(paplan_rappids_scenes PUBLIC paplan::core paplan_testing PRIVATE paplan_warnings)
paplan_test(pyramid_test)
paplan_test(pyramid_builder_test paplan_rappids_scenes)
paplan_test(bezier_test)
paplan_test(collision_checker_test paplan_rappids_scenes TBB::tbb)
paplan_test(depth_mesh_test paplan_rappids_scenes TBB::tbb)
paplan_test(frame_test opencv_core opencv_imgcodecs)
paplan_test(verify_command_test paplan_rappids_scenes opencv_core opencv_imgcodecs)
add_dependencies(verify_command_test paplan)

# Reliability: hostile CLI input (limits.h), and seeded scenes that are the same on every compiler.
paplan_test(hostile_input_test opencv_core opencv_imgcodecs)
add_dependencies(hostile_input_test paplan)
paplan_test(planner_scenes_test)

# libFuzzer targets (clang only): test/fuzz/README.md.
option(PAPLAN_FUZZ "Build the libFuzzer targets of test/fuzz (needs clang)" OFF)
if(PAPLAN_FUZZ)
  add_subdirectory(fuzz)
endif()
