#!/usr/bin/env bash
# Installs what is missing for the whole test suite (Debian/Ubuntu, apt-get), builds dsp in ./build
# and plans one path on a shipped map. Run as root or with sudo available.
#
#   ./scripts/setup.sh               # everything ./scripts/test.sh runs, the browser tests included
#   ./scripts/setup.sh --no-browser  # without chromium, node, npm and tests/browser's npm packages
#                                    # (a minimal machine; test.sh then says it skipped "browser")
set -euo pipefail
cd "$(dirname "$0")/.."

browser=1
for arg in "$@"; do
  case "$arg" in
    --no-browser) browser=0 ;;
    -h | --help)
      sed -n '2,7p' "$0"
      exit 0
      ;;
    *)
      echo "setup: unknown argument '$arg' (expected --no-browser)" >&2
      exit 2
      ;;
  esac
done

packages=(build-essential cmake liboctomap-dev libgtest-dev libbenchmark-dev libcli11-dev
          nlohmann-json3-dev libpng-dev
          # the Python package (bindings/python, docs/python.md) and its tests
          python3-dev python3-venv python3-pip python3-setuptools python3-wheel python3-numpy
          pybind11-dev python3-pytest python3-mypy python3-matplotlib)
# ROS 1 (Debian's packages) for ros/'s dsp_node and its tests: the C++ headers are in lib*-dev,
# the .msg files that message generation reads in ros-*-msgs, the Python messages for the test
# client in python3-*-msgs.
packages+=(ros-core libroscpp-dev catkin ros-message-generation libstd-msgs-dev
           libgeometry-msgs-dev libnav-msgs-dev libvisualization-msgs-dev ros-std-msgs
           ros-geometry-msgs ros-nav-msgs python3-rospy python3-nav-msgs python3-geometry-msgs)
if [ "$browser" -eq 1 ]; then
  # The browser tests of the HTML page (tests/browser): Debian's chromium, and node with npm;
  # Debian's nodejs and npm only when the machine has no node or npm of its own (a node from
  # elsewhere, e.g. NodeSource's, bundles npm and conflicts with Debian's npm package).
  packages+=(chromium)
  command -v node >/dev/null && command -v npm >/dev/null || packages+=(nodejs npm)
fi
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

if [ "$browser" -eq 1 ]; then
  # playwright-core and three, pinned by tests/browser/package-lock.json, from npm's registry;
  # again only when what is installed is not what the lock file pins.
  if ! cmp -s tests/browser/package-lock.json tests/browser/node_modules/.package-lock.json.source \
      2>/dev/null || [ ! -f tests/browser/node_modules/playwright-core/package.json ]; then
    echo "setup: npm ci in tests/browser (playwright-core, three)"
    (cd tests/browser && npm ci --no-audit --no-fund)
    cp tests/browser/package-lock.json tests/browser/node_modules/.package-lock.json.source
  fi
fi

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)" --target dsp

echo
echo "setup: planning on tests/data/movingai/2d/arena.map (Dragon Age: Origins, Moving AI Lab):"
./build/dsp plan --map tests/data/movingai/2d/arena.map --start 3,3 --goal 45,40
