# Cross-compiles paplan for 64-bit Arm Linux (aarch64) with Debian's cross toolchain
# (g++-aarch64-linux-gnu), against an arm64 sysroot of Debian packages, and runs the tests
# under user-mode emulation (qemu-aarch64-static). tools/setup.sh --arch arm64 makes the sysroot
# and uses this file; by hand:
#
#   cmake -S . -B build-arm64 -DCMAKE_TOOLCHAIN_FILE=tools/cmake/aarch64-linux-gnu.cmake \
#         -DPAPLAN_SYSROOT=/path/to/sysroot
#
# PAPLAN_SYSROOT is a directory holding arm64 Debian packages unpacked under their own paths
# (usr/include, usr/lib/aarch64-linux-gnu, ...). Left empty, the compiler's own search paths are
# used: a Debian machine with the arm64 packages installed through multiarch.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)

# CMake reads this file again for every try_compile; carry the sysroot into those.
set(PAPLAN_SYSROOT "" CACHE PATH "arm64 sysroot (Debian packages unpacked), empty for the compiler's own")
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES PAPLAN_SYSROOT)
if(PAPLAN_SYSROOT)
  set(CMAKE_SYSROOT "${PAPLAN_SYSROOT}")
  set(CMAKE_FIND_ROOT_PATH "${PAPLAN_SYSROOT}")
  set(_paplan_qemu_prefix -L "${PAPLAN_SYSROOT}")
else()
  set(_paplan_qemu_prefix -L /usr/aarch64-linux-gnu)
endif()
# Programs (the host's python3, nvcc) are the host's; libraries, headers and CMake packages are
# the target's only, so nothing x86-64 is linked by mistake.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# CTest and gtest_discover_tests run every test executable through the emulator. QEMU_CPU picks
# the emulated CPU (default max: NEON, SVE and SVE2).
find_program(PAPLAN_QEMU_AARCH64 qemu-aarch64-static qemu-aarch64)
if(PAPLAN_QEMU_AARCH64)
  set(CMAKE_CROSSCOMPILING_EMULATOR "${PAPLAN_QEMU_AARCH64};${_paplan_qemu_prefix}")
endif()
