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

packages=(
  build-essential cmake pkg-config
  libeigen3-dev libembree-dev libtbb-dev
  libopencv-dev libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev libopencv-calib3d-dev
  libgtest-dev libgmock-dev libbenchmark-dev nlohmann-json3-dev libcli11-dev libhwy-dev
  libpng-dev
  clang libclang-rt-14-dev llvm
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
