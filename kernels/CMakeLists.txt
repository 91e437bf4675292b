add_library(paplan_kernels
  embree_device.cc
  perception_reference.cc
)
add_library(paplan::kernels ALIAS paplan_kernels)
target_include_directories(paplan_kernels PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(paplan_kernels PUBLIC paplan::core embree PRIVATE paplan_warnings)
set_target_properties(paplan_kernels PROPERTIES POSITION_INDEPENDENT_CODE ON)
