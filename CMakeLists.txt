cmake_minimum_required(VERSION 3.20)
project(paplan VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(PAPLAN_WERROR "Treat warnings as errors (CI)" OFF)
option(PAPLAN_BUILD_TESTS "Build the GoogleTest suite" ON)
option(PAPLAN_BUILD_BENCH "Build the Google Benchmark binary" ON)
set(PAPLAN_SANITIZE "" CACHE STRING "Sanitizers, e.g. address;undefined")
set(PAPLAN_WITH_CUDA "AUTO" CACHE STRING "Build the CUDA backend: ON, OFF or AUTO (when nvcc is found)")

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(hwy REQUIRED)
if(PAPLAN_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(PAPLAN_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

# On 64-bit Arm gcc fuses a*b + c wherever it can (-ffp-contract=fast is its default for C++),
# while x86-64's baseline has no FMA: the same double code would round differently on the two,
# and seeded worlds and plans would drift apart in the last bits. Off, the scalar code rounds as
# it does on x86-64; the SIMD kernels fuse where they say so (MulAdd). docs/arm64.md.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64|ARM64)$")
  add_compile_options(-ffp-contract=off)
endif()

# Warnings and sanitizers for our own targets only (PRIVATE).
add_library(paplan_warnings INTERFACE)
target_compile_options(paplan_warnings INTERFACE -Wall -Wextra $<$<BOOL:${PAPLAN_WERROR}>:-Werror>)
if(PAPLAN_SANITIZE)
  string(REPLACE ";" "," _san "${PAPLAN_SANITIZE}")
  target_compile_options(paplan_warnings INTERFACE -fsanitize=${_san} -fno-omit-frame-pointer)
  target_link_options(paplan_warnings INTERFACE -fsanitize=${_san})
endif()

# The real sensor data of the tests and the benchmark ships with the repository
# (test/data/rgbd-frames/README.md). A plain variable: an old build directory's cache entry,
# which pointed outside the repository, is dropped.
unset(PAPLAN_DATA_DIR CACHE)
set(PAPLAN_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/test/data")
if((PAPLAN_BUILD_TESTS OR PAPLAN_BUILD_BENCH) AND NOT EXISTS "${PAPLAN_DATA_DIR}/rgbd-frames/frame-000150.depth.png")
  message(FATAL_ERROR "paplan: the test data is missing from ${PAPLAN_DATA_DIR}/rgbd-frames")
endif()

# Install layout (cmake --install): headers under include/paplan, the static libraries, and
# the CMake package paplan (lib/cmake/paplan) whose targets are paplan::core, paplan::kernels
# and paplan::scheduler. Each library's CMakeLists.txt installs itself into paplanTargets.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set(PAPLAN_INSTALL_CMAKEDIR "${CMAKE_INSTALL_LIBDIR}/cmake/paplan")

add_subdirectory(core)
add_subdirectory(kernels)
add_subdirectory(scheduler)
add_subdirectory(tools)

install(EXPORT paplanTargets NAMESPACE paplan:: FILE paplanTargets.cmake DESTINATION "${PAPLAN_INSTALL_CMAKEDIR}")
configure_package_config_file(tools/cmake/paplanConfig.cmake.in "${CMAKE_CURRENT_BINARY_DIR}/paplanConfig.cmake"
                              INSTALL_DESTINATION "${PAPLAN_INSTALL_CMAKEDIR}")
# 0.x: a new minor version may change the interface.
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/paplanConfigVersion.cmake"
                                 COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/paplanConfig.cmake" "${CMAKE_CURRENT_BINARY_DIR}/paplanConfigVersion.cmake"
        DESTINATION "${PAPLAN_INSTALL_CMAKEDIR}")
if(PAPLAN_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(PAPLAN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(test)
endif()
