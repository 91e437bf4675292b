#!/usr/bin/env bash
# Installs what paplan needs from Debian 12 packages (only what is missing), then configures
# and builds it in Release into ./build. Re-running is cheap: apt is skipped when everything
# is installed, and the build is incremental.
#
#   tools/setup.sh            # install + build
#   PAPLAN_WERROR=ON tools/setup.sh   # as CI does: warnings are errors
#   BUILD_DIR=out tools/setup.sh      # another build directory
#   tools/setup.sh --arch arm64       # cross-build for 64-bit Arm into ./build-arm64 (docs/arm64.md)
#
# On an arm64 board the plain command builds natively: the package names are the same.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
jobs="${JOBS:-$(nproc)}"
arch=native
while (($#)); do
  case "$1" in
    --arch) (($# >= 2)) || { echo "setup: --arch needs a value (arm64)" >&2; exit 2; }; arch="$2"; shift 2 ;;
    --arch=*) arch="${1#--arch=}"; shift ;;
    -h | --help) sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed '$d'; exit 0 ;;
    *) echo "setup: unknown argument '$1' (tools/setup.sh [--arch arm64])" >&2; exit 2 ;;
  esac
done
case "$arch" in
  native) build_dir="${BUILD_DIR:-$root/build}" ;;
  arm64 | aarch64) arch=arm64; build_dir="${BUILD_DIR:-$root/build-arm64}" ;;
  *) echo "setup: --arch '$arch' is not supported (arm64)" >&2; exit 2 ;;
esac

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

# --arch arm64: the build machine's cross toolchain and emulator (Debian packages of this machine)...
cross_packages=(
  build-essential make binutils cmake g++-aarch64-linux-gnu
  # The tests run under user-mode emulation (CMAKE_CROSSCOMPILING_EMULATOR).
  qemu-user-static
  # Unpacks the arm64 packages below into the sysroot, without installing them on this machine.
  mmdebstrap
)
# ... and the arm64 packages of the sysroot the cross build compiles and links against (the same
# libraries as above: headers, CMake configs, and the shared libraries the programs load).
arm64_packages=(
  libc6 libc6-dev libgcc-s1 libstdc++6 libstdc++-12-dev
  libeigen3-dev libembree-dev libtbb-dev libopencv-dev libgtest-dev libgmock-dev libbenchmark-dev
  nlohmann-json3-dev libcli11-dev libhwy-dev libpng-dev
  libembree3-3 libtbb12 libhwy1 libbenchmark1debian libpng16-16
  libopencv-core406 libopencv-imgproc406 libopencv-imgcodecs406 libopencv-calib3d406
)

sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
install_missing() {  # install_missing PACKAGE...
  local missing=() p
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if ((${#missing[@]})); then
    echo "setup: installing ${missing[*]}" >&2
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
  fi
}

if [ "$arch" = arm64 ]; then
  # Debian 12's arm64 -dev packages cannot all be installed beside the amd64 ones (multiarch
  # would remove libopencv-dev:amd64), so they are unpacked into a sysroot of their own instead:
  # SYSROOT, by default ~/.cache/paplan/sysroot-arm64, made again when the list above changes.
  # Outside the source tree: ccache (CCACHE_BASEDIR, as .ci/run sets it) would rewrite a
  # --sysroot inside it to a relative path, which breaks the compiler's header search.
  # var/lib/paplan-sysroot/files maps each file to its package (tools/check_packages.sh).
  install_missing "${cross_packages[@]}"
  sysroot="${SYSROOT:-${XDG_CACHE_HOME:-$HOME/.cache}/paplan/sysroot-arm64}"
  stamp="$sysroot/var/lib/paplan-sysroot/packages"
  want="$(printf '%s\n' "${arm64_packages[@]}")"
  if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
    mirror="${DEBIAN_MIRROR:-http://deb.debian.org/debian}"
    security="${DEBIAN_SECURITY_MIRROR:-http://deb.debian.org/debian-security}"
    echo "setup: unpacking ${#arm64_packages[@]} arm64 packages and their dependencies into $sysroot" >&2
    $sudo rm -rf "$sysroot"
    mkdir -p "$(dirname "$sysroot")"
    include="$(IFS=,; echo "${arm64_packages[*]}")"
    $sudo mmdebstrap --quiet --variant=extract --arch=arm64 --include="$include" --skip=cleanup/apt/cache \
      bookworm "$sysroot" "deb $mirror bookworm main" "deb $mirror bookworm-updates main" \
      "deb $security bookworm-security main"
    $sudo chown -R "$(id -u):$(id -g)" "$sysroot"
    mkdir -p "$(dirname "$stamp")"
    # Each package's file list ("/usr/lib/.../libz.so.1<TAB>zlib1g"), $jobs packages at a time.
    find "$sysroot/var/cache/apt/archives" -name '*.deb' -print0 | xargs -0 -r -n 16 -P "$jobs" sh -c '
      for deb; do
        pkg="$(dpkg-deb -f "$deb" Package)"
        dpkg-deb --fsys-tarfile "$deb" | tar -t | sed -n "s|^\./\(..*[^/]\)\$|/\1\t$pkg|p" >"$deb.files"
      done' sh
    cat "$sysroot"/var/cache/apt/archives/*.deb.files | LC_ALL=C sort >"$sysroot/var/lib/paplan-sysroot/files"
    rm -f "$sysroot"/var/cache/apt/archives/*.deb "$sysroot"/var/cache/apt/archives/*.deb.files
    # Absolute symlinks (libz.so -> /lib/...) would leave the sysroot: make them relative.
    find "$sysroot" -type l -lname '/*' -print0 | while IFS= read -r -d '' link; do
      ln -sfn "$(realpath -m --relative-to="$(dirname "$link")" "$sysroot$(readlink "$link")")" "$link"
    done
    # What the packages' install scripts would register with update-alternatives (they do not
    # run here): OpenCV loads libblas.so.3 and liblapack.so.3, the reference BLAS and LAPACK.
    for lib in blas/libblas.so.3 lapack/liblapack.so.3; do
      ln -sfn "$lib" "$sysroot/usr/lib/aarch64-linux-gnu/$(basename "$lib")"
    done
    echo "$want" >"$stamp"
  fi
  echo "setup: configuring $build_dir (Release, aarch64, sysroot $sysroot)" >&2
  cmake -S "$root" -B "$build_dir" -DCMAKE_BUILD_TYPE=Release -DPAPLAN_WERROR="${PAPLAN_WERROR:-OFF}" \
    -DCMAKE_TOOLCHAIN_FILE="$root/tools/cmake/aarch64-linux-gnu.cmake" -DPAPLAN_SYSROOT="$sysroot" \
    -DPAPLAN_WITH_CUDA=OFF -DPAPLAN_BUILD_BENCH="${PAPLAN_BUILD_BENCH:-ON}" \
    -DPAPLAN_NATIVE_BUILD="${NATIVE_BUILD_DIR:-$root/build}" >/dev/null
  # BUILD_TARGETS="a b": only those (.ci/run builds what its emulated subset runs).
  echo "setup: building ${BUILD_TARGETS:-everything} with $jobs jobs" >&2
  # shellcheck disable=SC2086  # a list of target names
  cmake --build "$build_dir" -j "$jobs" ${BUILD_TARGETS:+--target $BUILD_TARGETS}
  exit 0
fi

install_missing "${packages[@]}"

echo "setup: configuring $build_dir (Release)" >&2
cmake -S "$root" -B "$build_dir" -DCMAKE_BUILD_TYPE=Release -DPAPLAN_WERROR="${PAPLAN_WERROR:-OFF}" >/dev/null
echo "setup: building with $jobs jobs" >&2
cmake --build "$build_dir" -j "$jobs"
