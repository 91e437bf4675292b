#!/usr/bin/env bash
# The installed library works for another project: installs BUILD_DIR into a temporary prefix,
# configures and builds test/install_consumer against it alone (find_package(paplan)), runs it
# and checks that it planned. The README's "Use as a library" shows these two files verbatim.
#
#   test/install_consumer_test.sh BUILD_DIR CXX_COMPILER
set -euo pipefail
build_dir="$1"
cxx="$2"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
unset CMAKE_CXX_COMPILER_LAUNCHER  # a plain build: the consumer is one file

readme="$(<"$here/../README.md")"
for f in CMakeLists.txt main.cc; do
  [[ "$readme" == *"$(<"$here/install_consumer/$f")"* ]] ||
    { echo "install_consumer: README.md does not show test/install_consumer/$f as it is" >&2; exit 1; }
done

cmake --install "$build_dir" --prefix "$work/prefix" >"$work/install.log"
for f in include/paplan/scheduler/frame_planner.h include/paplan/core/depth_image.h \
         include/paplan/kernels/perception_engine.h lib/cmake/paplan/paplanConfig.cmake \
         lib/cmake/paplan/paplanConfigVersion.cmake lib/cmake/paplan/paplanTargets.cmake; do
  [ -f "$work/prefix/$f" ] || { echo "install_consumer: $f was not installed" >&2; exit 1; }
done
cmake -S "$here/install_consumer" -B "$work/build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER="$cxx" \
  -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_FIND_PACKAGE_NO_PACKAGE_REGISTRY=ON
# The package must come from the prefix, not from a build tree.
grep -q "^paplan_DIR:PATH=$work/prefix/" "$work/build/CMakeCache.txt" ||
  { echo "install_consumer: paplan was not found in the prefix" >&2; exit 1; }
cmake --build "$work/build"
out="$("$work/build/paplan_consumer")"
echo "$out"
[[ "$out" =~ ^plan:\ end\ point\ \(([0-9]+)\.[0-9]+,\ -?[0-9.]+,\ -?[0-9.]+\)\ m\ after\ [0-9.]+\ s$ ]] ||
  { echo "install_consumer: unexpected output" >&2; exit 1; }
# The end point lies between the vehicle (x = 0) and the wall (x = 6 m).
x_whole="${BASH_REMATCH[1]}"
((x_whole < 6)) || { echo "install_consumer: the end point is not before the wall" >&2; exit 1; }
