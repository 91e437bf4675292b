add_executable(paplan_bench
  perception_reference_bench.cc
)
target_link_libraries(paplan_bench PRIVATE paplan::scheduler benchmark::benchmark benchmark::benchmark_main paplan_warnings)
# Perception engine per backend, vectorisation axes, and the core's FMA peak.
# The information kernels the axis measurement retired (information_axis_bench.cc) are built
# here from the kernels' per-target parts (kernels/information_kernels-inl.h).
target_sources(paplan_bench PRIVATE perception_engine_bench.cc information_axis_bench.cc fma_peak_bench.cc
                                    batch_feasibility_bench.cc)
target_link_libraries(paplan_bench PRIVATE hwy::hwy)
target_include_directories(paplan_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/kernels)
# Collision checking: the RAPPIDS scene generator is shared with the tests.
target_sources(paplan_bench PRIVATE collision_bench.cc ${PROJECT_SOURCE_DIR}/test/testing/rappids_scenes.cc)
target_include_directories(paplan_bench PRIVATE ${PROJECT_SOURCE_DIR}/test)
# The real RGB-D frames (test/data/rgbd-frames).
target_compile_definitions(paplan_bench PRIVATE PAPLAN_DATA_DIR="${PAPLAN_DATA_DIR}")
# End-to-end planning frames.
target_sources(paplan_bench PRIVATE frame_planner_bench.cc)
