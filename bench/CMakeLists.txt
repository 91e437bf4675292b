add_executable(paplan_bench
  perception_reference_bench.cc
)
target_link_libraries(paplan_bench PRIVATE paplan::scheduler benchmark::benchmark benchmark::benchmark_main paplan_warnings)
# Perception engine per backend, vectorisation axes, and the core's FMA peak (issue 6).
target_sources(paplan_bench PRIVATE perception_engine_bench.cc fma_peak_bench.cc batch_feasibility_bench.cc)
target_link_libraries(paplan_bench PRIVATE hwy::hwy)
target_include_directories(paplan_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
