include(GoogleTest)

# The command the CLI tests run as `paplan`. In a cross build (tools/cmake/aarch64-linux-gnu.cmake)
# it is a two-line script that runs the target's paplan under the emulator, so that the tests'
# shell commands, and a README example that puts its folder on PATH, run it as they would natively.
if(CMAKE_CROSSCOMPILING AND CMAKE_CROSSCOMPILING_EMULATOR)
  list(JOIN CMAKE_CROSSCOMPILING_EMULATOR "' '" _emulator)
  set(PAPLAN_TEST_BINARY "${CMAKE_CURRENT_BINARY_DIR}/emulated/paplan")
  file(GENERATE OUTPUT "${PAPLAN_TEST_BINARY}"
       CONTENT "#!/bin/sh\nexec '${_emulator}' '$<TARGET_FILE:paplan>' \"$@\"\n"
       FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
else()
  set(PAPLAN_TEST_BINARY "$<TARGET_FILE:paplan>")
endif()

add_library(paplan_testing INTERFACE)
target_include_directories(paplan_testing INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(paplan_testing INTERFACE
  PAPLAN_DATA_DIR="${PAPLAN_DATA_DIR}"
  PAPLAN_BINARY="${PAPLAN_TEST_BINARY}")

# A unit test's time limit: 300 s, and four times that in a sanitized build (PAPLAN_SANITIZE),
# where UBSan on Eigen's fixed-size products alone costs 15x (docs/decisions.md, "What CI runs").
# PAPLAN_TEST_SANITIZED tells the tests (testing/sanitized.h): the few that repeat the float64
# perception reference over many seeded frames run fewer of them there.
if(PAPLAN_SANITIZE)
  set(PAPLAN_UNIT_TEST_TIMEOUT 1200)
  target_compile_definitions(paplan_testing INTERFACE PAPLAN_TEST_SANITIZED=1)
elseif(CMAKE_CROSSCOMPILING)
  # Under the emulator (docs/arm64.md) the same tests, with the sanitized builds' case counts.
  set(PAPLAN_UNIT_TEST_TIMEOUT 1200)
  target_compile_definitions(paplan_testing INTERFACE PAPLAN_TEST_EMULATED=1)
else()
  set(PAPLAN_UNIT_TEST_TIMEOUT 300)
endif()

# The test sources themselves build at -O1 in Release: the code under test is the libraries',
# built with the project's flags; what a test file adds is its assertions, and GoogleTest's and
# Eigen's templates, whose -O3 code generation took 43 s of a 405 s clean build and saves a few
# seconds of the suite (docs/decisions.md, "What CI runs"). -O1 keeps the IEEE arithmetic of -O3:
# no -ffast-math, and no fused multiply-adds at either level (x86-64's baseline has none, and the
# arm64 build sets -ffp-contract=off), so every value is the same.
set(PAPLAN_TEST_OPT $<$<CONFIG:Release>:-O1>)

# One test binary per source file it covers (STYLE "Tests").
function(paplan_test name)
  add_executable(${name} ${name}.cc)
  target_compile_options(${name} PRIVATE ${PAPLAN_TEST_OPT})
  target_link_libraries(${name} PRIVATE paplan::scheduler paplan_testing GTest::gtest GTest::gtest_main paplan_warnings ${ARGN})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${PAPLAN_UNIT_TEST_TIMEOUT})
endfunction()

paplan_test(polynomial_test)
paplan_test(trajectory_test)
paplan_test(flatness_test)
paplan_test(yaw_policy_test)
paplan_test(feasibility_test)
paplan_test(camera_test)
paplan_test(depth_image_test opencv_core opencv_imgcodecs)
paplan_test(config_test)
paplan_test(json_text_test)
paplan_test(json_reader_test)
paplan_test(cost_scenario_test)
paplan_test(planner_options_test)
target_compile_definitions(planner_options_test PRIVATE PAPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
paplan_test(candidate_sampler_test)
paplan_test(frame_candidates_test)
paplan_test(perception_reference_test)
paplan_test(frame_planner_test)
paplan_test(frame_collision_test)
paplan_test(planner_test)
paplan_test(planner_session_test)
paplan_test(planner_faults_test)
paplan_test(plan_command_test opencv_core opencv_imgcodecs)
add_dependencies(plan_command_test paplan)
paplan_test(sim_command_test)
add_dependencies(sim_command_test paplan)
paplan_test(paplan_cli_test)
add_dependencies(paplan_cli_test paplan)
paplan_test(cli_common_test paplan_cli)
# Perception engine and kernels.
paplan_test(perception_engine_test hwy::hwy)
paplan_test(cost_command_test)
paplan_test(cost_evaluation_test)
add_dependencies(cost_command_test paplan)
paplan_test(candidate_batch_test)
paplan_test(pose_covariance_test)
paplan_test(perception_simd_test hwy::hwy)

# The simulator (tools/sim).
paplan_test(sim_world_test paplan_sim)
paplan_test(sim_worlds_test paplan_sim)
paplan_test(sim_depth_camera_test paplan_sim opencv_core)
paplan_test(sim_feature_sensor_test paplan_sim)
paplan_test(sim_vio_test paplan_sim opencv_core opencv_calib3d)
paplan_test(sim_vehicle_test paplan_sim)
paplan_test(frame_memory_test paplan_sim)
paplan_test(sim_closed_loop_test paplan_sim)
paplan_test(sim_planner_test paplan_cli paplan_sim)
paplan_test(sim_faults_test paplan_sim)
paplan_test(sim_records_test paplan_sim)
paplan_test(sim_atomic_file_test paplan_sim)
paplan_test(sim_report_test paplan_sim opencv_core opencv_imgproc opencv_imgcodecs)
paplan_test(sim_sweep_test paplan_sim opencv_core opencv_imgcodecs)
add_dependencies(sim_sweep_test paplan)
paplan_test(batch_feasibility_test)

# Collision checking: RAPPIDS pyramids verified by Embree.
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

# Set-up and packaging. PackageList: tools/setup.sh installs every Debian package this build and
# these tests use (tools/check_packages.sh). InstallConsumer: `cmake --install` gives a package
# that another project builds against (test/install_consumer).
add_test(NAME PackageList COMMAND bash ${PROJECT_SOURCE_DIR}/tools/check_packages.sh ${PROJECT_BINARY_DIR})
set_tests_properties(PackageList PROPERTIES TIMEOUT 120)
add_test(NAME InstallConsumer
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer_test.sh ${PROJECT_BINARY_DIR} ${CMAKE_CXX_COMPILER})
set_tests_properties(InstallConsumer PROPERTIES TIMEOUT 180)

# --- The sweep tool (tools/sweep, docs/sweep.md): closed-loop studies on Dask. -------------------
# Each flies short cells on the test worlds through tools/sweep/sweep.py (test/sweep_test.py, its
# studies in test/sweep/); Release only (.ci/run's release_only), under 2 minutes each on 2 cores.
# A real dask-scheduler and two dask-workers, one SIGKILLed with a cell in flight: every file
# byte-identical to a serial run.
add_test(NAME SweepClusterWorkerKilled
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/sweep_test.py cluster ${PROJECT_SOURCE_DIR} $<TARGET_FILE:paplan>)
# The tool SIGKILLed mid-study, then --resume; a changed option, seed or binary named per cell.
add_test(NAME SweepResumeAfterKill
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/sweep_test.py resume ${PROJECT_SOURCE_DIR} $<TARGET_FILE:paplan>)
# Bad studies and commands: exit 2, one line naming the field.
add_test(NAME SweepBadStudy
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/sweep_test.py bad ${PROJECT_SOURCE_DIR} $<TARGET_FILE:paplan>)
# `sweep report` writes the bytes `sweep run` wrote; a changed cell is refused.
add_test(NAME SweepReport
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/sweep_test.py report ${PROJECT_SOURCE_DIR} $<TARGET_FILE:paplan>)
# The trade-off curve (test/sweep/tradeoff.yaml, docs/simulator.md): k_perc 0 on the aware side is
# the agnostic planner at its default 5 m/s, so those two points must agree exactly (in every
# error, pooled over two world seeds); the report again gives the same bytes.
add_test(NAME SimTradeoff
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/sweep_test.py tradeoff ${PROJECT_SOURCE_DIR} $<TARGET_FILE:paplan>)
set_tests_properties(SweepClusterWorkerKilled SweepResumeAfterKill SweepBadStudy SweepReport SimTradeoff
  PROPERTIES TIMEOUT 180)
# tools/closed_loop_sweep.sh, the wrapper of tools/sweep/studies/closed_loop.yaml, on the plane:
# the counts in summary.md, SIM_ARGS in every cell's record, a SIM_ARGS paplan sim refuses named
# (exit 2) before anything flies.
add_test(NAME ClosedLoopSweep
  COMMAND bash -c "rm -rf sweep sweep_bad && SIM_ARGS='--depth-sensor default' bash ${PROJECT_SOURCE_DIR}/tools/closed_loop_sweep.sh sweep --serial && grep -q '| plane | aware | 300 | 2 | 2 | 0 | 0 |' sweep/summary.md && grep -A1 -e '\"--depth-sensor\",' 'sweep/cells/world=plane,world-seed=1,planner=aware,candidates=300/cell.json' | grep -q '\"default\"' && SIM_ARGS='--depth-sensor bogus' bash ${PROJECT_SOURCE_DIR}/tools/closed_loop_sweep.sh sweep_bad 2>bad.log; test $? -eq 2 && grep -q 'options.depth-sensor' bad.log && test ! -e sweep_bad/cells"
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(ClosedLoopSweep PROPERTIES TIMEOUT 180
  ENVIRONMENT "PAPLAN=$<TARGET_FILE:paplan>;WORLDS=plane;WORLD_SEEDS=1;PLANNERS=aware;CANDIDATES=300;RUNS=2")
# The same with the yaw rule and a speed sweep (on the default LocalCluster): the yaw and v_max
# columns, and the "Success against speed" table, one row per v_max.
add_test(NAME ClosedLoopSweepSpeed
  COMMAND bash -c "rm -rf sweep_speed && bash ${PROJECT_SOURCE_DIR}/tools/closed_loop_sweep.sh sweep_speed && grep -q '| plane | aware | 300 | velocity | 1.5 | 1 |' sweep_speed/summary.md && grep -q '### Success against speed' sweep_speed/speed.md && grep -q '| plane | aware | 300 | velocity | 3 | 1 |' sweep_speed/speed.md && test -f 'sweep_speed/cells/world=plane,world-seed=1,planner=aware,candidates=300,yaw-mode=velocity,v-max=3/cell.json'"
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(ClosedLoopSweepSpeed PROPERTIES TIMEOUT 180
  ENVIRONMENT "PAPLAN=$<TARGET_FILE:paplan>;WORLDS=plane;WORLD_SEEDS=1;PLANNERS=aware;CANDIDATES=300;RUNS=1;YAW_MODES=velocity;VMAXES=1.5 3")
# --- end of the sweep tool's tests -------------------------------------------------------------

# The estimate's drift between frames against the frame memory's bound (docs/scheduler.md), from
# a flight's frames.csv; a folder without one is an error.
add_test(NAME SimRelativeDrift
  COMMAND bash -c "rm -rf drift && $<TARGET_FILE:paplan> sim --world plane --runs 1 --seed 3 --candidates 300 --max-duration-s 6 --out drift >/dev/null 2>&1 && /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/sim/relative_drift.py drift | grep -q 'frame pairs [1-9][0-9]*: e/s median' && ! /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/sim/relative_drift.py drift/none 2>/dev/null"
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(SimRelativeDrift PROPERTIES TIMEOUT 120)

# Its equal-speed reading (interpolation, the end point within 5 % in speed, standard errors), without
# flights.
add_test(NAME SimTradeoffEqualSpeed COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tradeoff_test.py ${PROJECT_SOURCE_DIR})

# Every link between the repository's Markdown pages names a file that exists, and every anchor a
# heading of its page (the reference pages and docs/results/ link to each other throughout).
add_test(NAME DocLinks COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/doc_links_test.py ${PROJECT_SOURCE_DIR})

# `paplan sim` killed with SIGKILL at 36 random moments: every output file is the previous run's
# or the new run's, never a torn one (tools/sim/include/sim/atomic_file.h).
add_test(NAME SimKill COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/sim_kill_test.py $<TARGET_FILE:paplan> 16)
set_tests_properties(SimKill PROPERTIES TIMEOUT 300)

# The paper-style comparison over a sweep (tools/sim/paper_table.py) on a made-up sweep folder.
add_test(NAME SimPaperTable COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/paper_table_test.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(SimPaperTable PROPERTIES TIMEOUT 60)

# The decided-candidates comparison against RAPPIDS (bench/compare_rappids_frame.py).
if(TARGET paplan_bench)
  add_test(NAME CompareRappidsFrame
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/compare_rappids_frame_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
  set_tests_properties(CompareRappidsFrame PROPERTIES TIMEOUT 120)
endif()

# The streaming planner `paplan run` and the Python module (README "Interfaces").
paplan_test(run_command_test opencv_core opencv_imgcodecs)
add_dependencies(run_command_test paplan)
target_compile_definitions(run_command_test PRIVATE PAPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(TARGET paplan_python)
  add_test(NAME python_module_test
           COMMAND ${PYTHON_EXECUTABLE} -m unittest -v test_paplan
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/tools/python)
  set_tests_properties(python_module_test PROPERTIES
    TIMEOUT 300
    ENVIRONMENT "PYTHONPATH=$<TARGET_FILE_DIR:paplan_python>;PAPLAN_README=${PROJECT_SOURCE_DIR}/README.md")
else()
  add_test(NAME python_module_test COMMAND sh -c "echo 'skipped: pybind11 was not found when configuring (pybind11-dev, python3-pybind11)'; exit 77")
  set_tests_properties(python_module_test PROPERTIES SKIP_RETURN_CODE 77)
endif()

# The ROS 1 node (tools/ros): its own rosmaster on a free port, rospy publishers. ros_node_test
# runs the node directly; ros_vio_markers_test feeds it the landmark messages of VIOs
# (VINS-Fusion, ROVIO, OpenVINS) and checks its rviz markers; ros_launch_test runs it through
# roslaunch and the launch file on the real kitchen sequence, checking the plans with the Python
# module's Embree verifier.
set(_ros_skip "")
set(_ros_vio_skip "")
set(_ros_launch_skip "")
if(NOT TARGET paplan_ros)
  set(_ros_skip "roscpp or the ROS message headers were not found when configuring")
  set(_ros_vio_skip "${_ros_skip}")
  set(_ros_launch_skip "${_ros_skip}")
else()
  execute_process(COMMAND ${PYTHON_EXECUTABLE} -c "import rospy, rosmaster, rosgraph, numpy"
                  RESULT_VARIABLE _ros_py OUTPUT_QUIET ERROR_QUIET)
  if(NOT _ros_py EQUAL 0)
    set(_ros_skip "${PYTHON_EXECUTABLE} cannot import rospy, rosmaster and numpy (python3-rospy, python3-rosmaster)")
  endif()
  execute_process(COMMAND ${PYTHON_EXECUTABLE} -c "import rospy, rosmaster, rosgraph, numpy, visualization_msgs.msg, yaml"
                  RESULT_VARIABLE _ros_vio_py OUTPUT_QUIET ERROR_QUIET)
  if(NOT _ros_vio_py EQUAL 0)
    set(_ros_vio_skip "${PYTHON_EXECUTABLE} cannot import rospy, visualization_msgs and yaml (python3-rospy, python3-visualization-msgs, python3-yaml)")
  endif()
  execute_process(COMMAND ${PYTHON_EXECUTABLE} -c "import rospy, rosmaster, roslaunch, numpy, scipy, cv2"
                  RESULT_VARIABLE _ros_launch_py OUTPUT_QUIET ERROR_QUIET)
  if(NOT TARGET paplan_python)
    set(_ros_launch_skip "the Python module paplan is not built (pybind11-dev, python3-pybind11)")
  elseif(NOT _ros_launch_py EQUAL 0)
    set(_ros_launch_skip "${PYTHON_EXECUTABLE} cannot import roslaunch, scipy and cv2 (python3-roslaunch, python3-scipy, python3-opencv)")
  endif()
endif()
# A test that runs the command given after its timeout, or, when `skip` (the reason) is not
# empty, one that prints why and exits 77 (ctest's "Skipped").
function(paplan_test_unless skip name timeout)
  if(skip STREQUAL "")
    add_test(NAME ${name} COMMAND ${ARGN})
    set_tests_properties(${name} PROPERTIES TIMEOUT ${timeout})
  else()
    add_test(NAME ${name} COMMAND sh -c "echo 'skipped: ${skip}'; exit 77")
    set_tests_properties(${name} PROPERTIES SKIP_RETURN_CODE 77)
  endif()
endfunction()
paplan_test_unless("${_ros_skip}" ros_node_test 180
                   ${PYTHON_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/ros/test_paplan_ros.py $<TARGET_FILE:paplan_ros>)
# The node under faulty inputs: depth or odometry that stops, odometry that jumps, stamps out of
# order, depth faster than it plans, depth paired with the odometry at its stamp.
paplan_test_unless("${_ros_skip}" ros_faults_test 240
                   ${PYTHON_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/ros/test_paplan_ros_faults.py $<TARGET_FILE:paplan_ros>)
paplan_test_unless("${_ros_vio_skip}" ros_vio_markers_test 180
                   ${PYTHON_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/ros/test_paplan_ros_vio.py $<TARGET_FILE:paplan_ros>)
paplan_test_unless("${_ros_launch_skip}" ros_launch_test 300
                   ${PYTHON_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/ros/test_paplan_ros_launch.py
                   $<TARGET_FILE:paplan_ros> ${PAPLAN_DATA_DIR})
if(_ros_launch_skip STREQUAL "")
  set_tests_properties(ros_launch_test PROPERTIES ENVIRONMENT "PYTHONPATH=$<TARGET_FILE_DIR:paplan_python>")
endif()
# A recorded flight replayed with `rosbag play` at real time into the launch file's node: every
# depth frame counted, every frame paired with the odometry at its stamp, every trajectory
# published starting at the odometry (tools/ros/test_paplan_ros_bag.py).
set(_ros_bag_skip "${_ros_launch_skip}")
if(_ros_bag_skip STREQUAL "")
  execute_process(COMMAND ${PYTHON_EXECUTABLE} -c "import rosbag, roslaunch, scipy, cv2"
                  RESULT_VARIABLE _ros_bag_py OUTPUT_QUIET ERROR_QUIET)
  find_program(PAPLAN_ROSBAG rosbag)
  if(NOT _ros_bag_py EQUAL 0 OR NOT PAPLAN_ROSBAG)
    set(_ros_bag_skip "${PYTHON_EXECUTABLE} cannot import rosbag, or there is no rosbag command (python3-rosbag)")
  endif()
endif()
paplan_test_unless("${_ros_bag_skip}" ros_bag_test 300
                   ${PYTHON_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/ros/test_paplan_ros_bag.py
                   $<TARGET_FILE:paplan_ros> ${PAPLAN_DATA_DIR})
set_tests_properties(ros_bag_test PROPERTIES ENVIRONMENT "PAPLAN_README=${PROJECT_SOURCE_DIR}/README.md")

# Reliability: hostile CLI input (limits.h), and seeded scenes that are the same on every compiler.
paplan_test(hostile_input_test opencv_core opencv_imgcodecs)
add_dependencies(hostile_input_test paplan)
paplan_test(planner_scenes_test)

# libFuzzer targets (clang only): test/fuzz/README.md.
option(PAPLAN_FUZZ "Build the libFuzzer targets of test/fuzz (needs clang)" OFF)
if(PAPLAN_FUZZ)
  add_subdirectory(fuzz)
endif()

# One stream, four entry points (test/conformance): the ROS node, `paplan run`, the Python module
# and a PlannerSession stepped directly (session_stream) give the same choices and counters on
# every frame of the kitchen stream, and resolve the planner to the same configuration. It needs
# the Python module; without the ROS node it compares the other three and says so.
add_executable(session_stream conformance/session_stream.cc)
target_link_libraries(session_stream PRIVATE paplan_cli paplan::scheduler paplan_warnings)
if(TARGET paplan_python AND _ros_launch_skip STREQUAL "")
  add_test(NAME conformance_test
           COMMAND ${PYTHON_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/conformance/conformance_test.py $<TARGET_FILE:paplan>
                   $<TARGET_FILE:session_stream> ${PAPLAN_DATA_DIR} $<TARGET_FILE:paplan_ros>)
elseif(TARGET paplan_python)
  add_test(NAME conformance_test
           COMMAND ${PYTHON_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/conformance/conformance_test.py $<TARGET_FILE:paplan>
                   $<TARGET_FILE:session_stream> ${PAPLAN_DATA_DIR})
else()
  add_test(NAME conformance_test COMMAND sh -c "echo 'skipped: the Python module paplan is not built'; exit 77")
  set_tests_properties(conformance_test PROPERTIES SKIP_RETURN_CODE 77)
endif()
if(TARGET paplan_python)
  set_tests_properties(conformance_test PROPERTIES TIMEOUT 600
                       ENVIRONMENT "PYTHONPATH=$<TARGET_FILE_DIR:paplan_python>")
endif()

# A cross build runs the unit tests, the CLI's included, under the emulator (docs/arm64.md). The
# tests of the scripts (the sweep tool, the simulator's kill and drift scripts, the RAPPIDS
# comparison) and the install-consumer build run x86-64 programs on the build's paplan: they stay
# with the native build, listed here as disabled. The Python module and the ROS node are not
# cross-built (no pybind11 or roscpp in the sysroot), so their tests say skipped.
if(CMAKE_CROSSCOMPILING)
  set(_native_only InstallConsumer SweepClusterWorkerKilled SweepResumeAfterKill SweepBadStudy SweepReport
      SimTradeoff ClosedLoopSweep ClosedLoopSweepSpeed SimRelativeDrift SimKill)
  if(TARGET paplan_bench)
    list(APPEND _native_only CompareRappidsFrame)
  endif()
  set_tests_properties(${_native_only} PROPERTIES DISABLED TRUE)
  # The package check sees a sysroot package that setup.sh's arm64 list stops naming.
  add_test(NAME PackageListNamesAMissingArm64Package
    COMMAND bash -c "sed 's/^  libembree3-3 /  /' '${PROJECT_SOURCE_DIR}/tools/setup.sh' >setup_missing.sh && ! grep -q '^  libembree3-3 ' setup_missing.sh && bash '${PROJECT_SOURCE_DIR}/tools/check_packages.sh' '${PROJECT_BINARY_DIR}' setup_missing.sh 2>missing.log; test $? -eq 1 && grep -q 'arm64_packages do not name' missing.log && grep -q '^  libembree3-3 ' missing.log"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(PackageListNamesAMissingArm64Package PROPERTIES TIMEOUT 120)
  # The same seeded work on both architectures: a native build of the same sources plans the
  # kitchen stream and the demo frames beside this build (test/cross_arch_test.py, docs/arm64.md).
  set(PAPLAN_NATIVE_BUILD "" CACHE PATH "A native build of the same sources, for CrossArch (tools/setup.sh --arch arm64: ./build)")
  if(EXISTS "${PAPLAN_NATIVE_BUILD}/tools/paplan" AND EXISTS "${PAPLAN_NATIVE_BUILD}/test/run_command_test")
    paplan_test_unless("" CrossArch 900
                       /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cross_arch_test.py ${PAPLAN_NATIVE_BUILD} ${PAPLAN_TEST_BINARY})
  else()
    paplan_test_unless("no native build at PAPLAN_NATIVE_BUILD '${PAPLAN_NATIVE_BUILD}' (tools/setup.sh first)" CrossArch 900)
  endif()
endif()

# The longest tests start first. A clean build's first `ctest -j2` has no timings kept yet
# (build/Testing/Temporary/CTestCostData.txt) and would run them in the order above, ending on
# conformance_test alone for minutes; COST orders them, longest first.
set_tests_properties(conformance_test PROPERTIES COST 300)
set_tests_properties(SimKill PROPERTIES COST 60)
