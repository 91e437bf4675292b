add_library(paplan_kernels
  embree_device.cc
  perception_reference.cc
  perception_engine.cc
  perception_simd.cc
)
add_library(paplan::kernels ALIAS paplan_kernels)
target_include_directories(paplan_kernels PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(paplan_kernels PUBLIC paplan::core embree PRIVATE paplan_warnings)
set_target_properties(paplan_kernels PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Perception engine (issue 6): Highway SIMD kernels, and the CUDA backend when nvcc is found.
target_link_libraries(paplan_kernels PRIVATE hwy::hwy)
# hwy/foreach_target.h re-includes perception_simd.cc by name (HWY_TARGET_INCLUDE).
target_include_directories(paplan_kernels PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
