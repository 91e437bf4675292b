add_library(paplan_scheduler
  cost_evaluation.cc
  frame_budget.cc
  frame_collision.cc
  frame_planner.cc
  frame_types.cc
  lane_runner.cc
  planner.cc
  planner_session.cc
  verifier.cc
)
add_library(paplan::scheduler ALIAS paplan_scheduler)
target_include_directories(paplan_scheduler PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                   $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(paplan_scheduler PUBLIC paplan::kernels TBB::tbb PRIVATE $<BUILD_INTERFACE:paplan_warnings>)
set_target_properties(paplan_scheduler PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME scheduler)

install(TARGETS paplan_scheduler EXPORT paplanTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
# GCC 12 reports std::optional<Choice> inside StepResult as maybe-uninitialized when the result
# is moved into an Expected (a known false positive of its optional/variant analysis).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(planner.cc PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
endif()
