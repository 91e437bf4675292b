add_library(paplan_kernels
  depth_mesh.cc
  embree_device.cc
  perception_reference.cc
  perception_engine.cc
  perception_simd.cc
)
add_library(paplan::kernels ALIAS paplan_kernels)
target_include_directories(paplan_kernels PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                 $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(paplan_kernels PUBLIC paplan::core embree PRIVATE $<BUILD_INTERFACE:paplan_warnings>)
set_target_properties(paplan_kernels PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME kernels)

# Perception engine: Highway SIMD kernels, and the CUDA backend when nvcc is found. PUBLIC:
# the public perception_simd.h includes Highway's aligned allocator.
target_link_libraries(paplan_kernels PUBLIC hwy::hwy)
# On 64-bit Arm the kernels are built for NEON only. They keep vectors in arrays and structs
# (a pose's rotation, the 21 information sums), which SVE's sizeless types forbid, so Highway's
# SVE targets do not compile. PUBLIC: the tests and the bench list the same targets
# (HWY_TARGETS) as the kernels were built for. docs/kernels.md, "On 64-bit Arm".
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64|ARM64)$")
  target_compile_definitions(paplan_kernels PUBLIC "HWY_DISABLED_TARGETS=(HWY_SVE|HWY_SVE2|HWY_SVE_256|HWY_SVE2_128)")
endif()
# hwy/foreach_target.h re-includes perception_simd.cc by name (HWY_TARGET_INCLUDE).
target_include_directories(paplan_kernels PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# Batched SPEC §4 checks, also Highway.
target_sources(paplan_kernels PRIVATE batch_feasibility.cc)

# Embree depth-mesh verifier: its scene commit runs under an isolated TBB context.
target_link_libraries(paplan_kernels PRIVATE TBB::tbb)

# CUDA backend of the perception engine. PAPLAN_WITH_CUDA: AUTO builds it when nvcc is
# found (also at /usr/local/cuda/bin), ON requires it, OFF skips it. The device code is an object
# library of its own so that the C++ warning flags (paplan_warnings) never reach nvcc.
set(PAPLAN_CUDA_BUILT OFF)
if(NOT PAPLAN_WITH_CUDA STREQUAL "OFF")
  if(NOT CMAKE_CUDA_COMPILER AND NOT DEFINED ENV{CUDACXX})
    find_program(PAPLAN_NVCC nvcc HINTS /usr/local/cuda/bin ENV CUDA_PATH PATH_SUFFIXES bin)
    if(PAPLAN_NVCC)
      set(CMAKE_CUDA_COMPILER "${PAPLAN_NVCC}" CACHE FILEPATH "CUDA compiler" FORCE)
    endif()
  endif()
  include(CheckLanguage)
  check_language(CUDA)
  if(CMAKE_CUDA_COMPILER)
    if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
      set(CMAKE_CUDA_ARCHITECTURES 80 90 CACHE STRING "CUDA architectures")
    endif()
    enable_language(CUDA)
    find_package(CUDAToolkit REQUIRED)
    set(PAPLAN_CUDA_BUILT ON)
  elseif(PAPLAN_WITH_CUDA STREQUAL "ON")
    message(FATAL_ERROR "PAPLAN_WITH_CUDA=ON but no CUDA compiler (nvcc) was found")
  endif()
endif()
if(PAPLAN_CUDA_BUILT)
  add_library(paplan_kernels_cuda OBJECT perception_cuda.cu)
  target_include_directories(paplan_kernels_cuda PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR})
  set_target_properties(paplan_kernels_cuda PROPERTIES CUDA_STANDARD 17 CUDA_STANDARD_REQUIRED ON
                                                       POSITION_INDEPENDENT_CODE ON)
  target_compile_options(paplan_kernels_cuda PRIVATE -Xcompiler=-Wall,-Wextra
                         $<$<BOOL:${PAPLAN_WERROR}>:--Werror=all-warnings>)
  target_link_libraries(paplan_kernels_cuda PRIVATE CUDA::cudart_static)
  target_sources(paplan_kernels PRIVATE $<TARGET_OBJECTS:paplan_kernels_cuda>)
  target_compile_definitions(paplan_kernels PRIVATE PAPLAN_HAVE_CUDA=1)
  # paplan_kernels was created before CUDA was enabled: give it the architectures too.
  set_target_properties(paplan_kernels PROPERTIES CUDA_ARCHITECTURES "${CMAKE_CUDA_ARCHITECTURES}")
  # The static runtime loads the driver at run time: binaries start on machines without CUDA.
  target_link_libraries(paplan_kernels PUBLIC CUDA::cudart_static)
  message(STATUS "paplan: CUDA backend ON (${CMAKE_CUDA_COMPILER}, architectures ${CMAKE_CUDA_ARCHITECTURES})")
else()
  message(STATUS "paplan: CUDA backend OFF")
endif()

install(TARGETS paplan_kernels EXPORT paplanTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
# With the CUDA backend, libpaplan_kernels.a holds the device code and the export names
# CUDA::cudart_static: paplanConfig.cmake then finds CUDAToolkit, looking first where this
# build found it.
set(PAPLAN_CUDA_BUILT ${PAPLAN_CUDA_BUILT} PARENT_SCOPE)
if(PAPLAN_CUDA_BUILT)
  get_filename_component(_cuda_root "${CUDAToolkit_BIN_DIR}" DIRECTORY)
  set(PAPLAN_CUDA_TOOLKIT_ROOT "${_cuda_root}" PARENT_SCOPE)
endif()
