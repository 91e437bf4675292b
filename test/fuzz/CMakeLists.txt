# libFuzzer targets for the input readers (README.md here). Configure with clang and
# -DPAPLAN_FUZZ=ON; PAPLAN_SANITIZE="address;undefined;fuzzer-no-link" instruments the libraries
# too. Each target also replays its committed corpus as a ctest (regression inputs included).
foreach(target frame_json cost_scenario depth_png planner_config)
  add_executable(fuzz_${target} fuzz_${target}.cc)
  target_link_libraries(fuzz_${target} PRIVATE paplan::scheduler paplan_warnings opencv_core opencv_imgcodecs)
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  add_test(NAME fuzz_${target}_corpus
           COMMAND fuzz_${target} -runs=0 -timeout=10 -rss_limit_mb=2048 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
endforeach()
