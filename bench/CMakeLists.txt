add_executable(paplan_bench
  perception_reference_bench.cc
)
target_link_libraries(paplan_bench PRIVATE paplan::scheduler benchmark::benchmark benchmark::benchmark_main paplan_warnings)
