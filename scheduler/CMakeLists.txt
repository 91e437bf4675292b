add_library(paplan_scheduler
  cost_evaluation.cc
  frame_collision.cc
  frame_planner.cc
  planner.cc
)
add_library(paplan::scheduler ALIAS paplan_scheduler)
target_include_directories(paplan_scheduler PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(paplan_scheduler PUBLIC paplan::kernels TBB::tbb PRIVATE paplan_warnings)
set_target_properties(paplan_scheduler PROPERTIES POSITION_INDEPENDENT_CODE ON)
