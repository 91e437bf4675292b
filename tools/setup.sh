#!/usr/bin/env bash
# Installs what paplan needs from Debian 12 packages (only what is missing), then configures
# and builds it in Release into ./build. Re-running is cheap: apt is skipped when everything
# is installed, and the build is incremental.
#
#   tools/setup.sh            # install + build
#   PAPLAN_WERROR=ON tools/setup.sh   # as CI does: warnings are errors
#   BUILD_DIR=out tools/setup.sh      # another build directory
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${BUILD_DIR:-$root/build}"
jobs="${JOBS:-$(nproc)}"

# Every Debian package the build and the tests use, named even where another one here depends
# on it; the test PackageList (tools/check_packages.sh) fails when one is missing.
packages=(
  # The compiler, make, cmake; binutils (readelf) for the package test.
  build-essential g++ make binutils cmake pkg-config
  # Libraries: headers and the CMake config files that find_package reads.
  libeigen3-dev libembree-dev libtbb-dev
  libopencv-dev libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev libopencv-calib3d-dev
  libgtest-dev libgmock-dev libbenchmark-dev nlohmann-json3-dev libcli11-dev libhwy-dev
  # The shared libraries that the built programs load (Debian 12 names).
  libstdc++6 libembree3-3 libtbb12 libhwy1 libbenchmark1debian libpng16-16
  libopencv-core406 libopencv-imgproc406 libopencv-imgcodecs406 libopencv-calib3d406
  pybind11-dev python3-pybind11 python3-dev python3-numpy
  libroscpp-dev libsensor-msgs-dev libnav-msgs-dev libgeometry-msgs-dev libtrajectory-msgs-dev libstd-msgs-dev
  python3-rospy python3-rosmaster python3-sensor-msgs python3-geometry-msgs python3-nav-msgs python3-std-msgs
  python3-trajectory-msgs
  # The ROS node's rviz markers (visualization_msgs/MarkerArray): the C++ headers, and the
  # Python messages its test subscribes with; the test reads the rviz config with PyYAML.
  libvisualization-msgs-dev python3-visualization-msgs python3-yaml
  # ros_launch_test: roslaunch runs the node from its launch file; the kitchen frames are read
  # with OpenCV and the poses turned into quaternions with SciPy.
  python3-roslaunch python3-opencv python3-scipy
  # What the ROS node's build finds (roscpp's Boost configs) and loads.
  libboost1.74-dev libboost-atomic1.74-dev libboost-chrono1.74-dev libboost-filesystem1.74-dev
  libboost-system1.74-dev libboost-thread1.74-dev
  libroscpp4d libroscpp-serialization0d librosconsole3d librostime1d libxmlrpcpp3d
  libpng-dev
  clang libclang-rt-14-dev llvm
  # The simulator's figures (tools/sim/plot_run.py, run by `paplan sim` with /usr/bin/python3).
  python3 python3-matplotlib
  # ros_bag_replay_test: a recorded flight written as a rosbag and replayed with `rosbag play`.
  python3-rosbag
  # The sweep tool (tools/sweep): studies on Dask distributed, its progress bar from tqdm.
  python3-distributed python3-tqdm
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}" >&2
  sudo=""
  if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

echo "setup: configuring $build_dir (Release)" >&2
cmake -S "$root" -B "$build_dir" -DCMAKE_BUILD_TYPE=Release -DPAPLAN_WERROR="${PAPLAN_WERROR:-OFF}" >/dev/null
echo "setup: building with $jobs jobs" >&2
cmake --build "$build_dir" -j "$jobs"
