#!/usr/bin/env bash
# Installs what is missing (Debian/Ubuntu, apt-get), builds dsp in ./build and plans one path on a
# shipped map. Run as root or with sudo available.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(build-essential cmake liboctomap-dev libgtest-dev libbenchmark-dev libcli11-dev
          nlohmann-json3-dev libpng-dev
          # the Python package (bindings/python, README "From Python") and its tests
          python3-dev python3-venv python3-pip python3-setuptools python3-wheel python3-numpy
          pybind11-dev python3-pytest python3-mypy python3-matplotlib)
# ROS 1 (Debian's packages) for ros/'s dsp_node and its tests: the C++ headers are in lib*-dev,
# the .msg files that message generation reads in ros-*-msgs, the Python messages for the test
# client in python3-*-msgs.
packages+=(ros-core libroscpp-dev catkin ros-message-generation libstd-msgs-dev
           libgeometry-msgs-dev libnav-msgs-dev libvisualization-msgs-dev ros-std-msgs
           ros-geometry-msgs ros-nav-msgs python3-rospy python3-nav-msgs python3-geometry-msgs)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  sudo_cmd=()
  [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update -qq || true
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq "${missing[@]}"
fi

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)" --target dsp

echo
echo "setup: planning on tests/data/movingai/2d/arena.map (Dragon Age: Origins, Moving AI Lab):"
./build/dsp plan --map tests/data/movingai/2d/arena.map --start 3,3 --goal 45,40
