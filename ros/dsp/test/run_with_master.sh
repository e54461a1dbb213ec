#!/usr/bin/env bash
# run_with_master.sh <devel dir> <command...>: runs a test against a real ROS master of its own,
# on loopback only (a free port of 127.0.0.1), every process under a timeout. The test client
# starts dsp_node itself. Used by ctest (cmake/dsp_ros.cmake).
set -euo pipefail
devel=$1
shift
export ROS_IP=127.0.0.1 ROS_HOSTNAME=127.0.0.1
port=$(/usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
export ROS_MASTER_URI="http://127.0.0.1:$port"
ROS_HOME=$(mktemp -d)
export ROS_HOME ROS_LOG_DIR="$ROS_HOME/log"
export PYTHONPATH="$devel/lib/python3/dist-packages${PYTHONPATH:+:$PYTHONPATH}"
export DSP_NODE="$devel/lib/dsp/dsp_node"
# roslaunch finds package dsp's launch files in the source tree and dsp_node in the devel space.
ROS_PACKAGE_PATH="$(cd "$(dirname "$0")/../.." && pwd)"
export ROS_PACKAGE_PATH CMAKE_PREFIX_PATH="$devel${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"

timeout 600 /usr/bin/rosmaster --core -p "$port" >"$ROS_HOME/master.log" 2>&1 &
master=$!
cleanup() {
  kill "$master" 2>/dev/null || true
  wait "$master" 2>/dev/null || true
  rm -rf "$ROS_HOME"
}
trap cleanup EXIT
# The master is up when it answers getPid.
for _ in $(seq 100); do
  if /usr/bin/python3 -c "import xmlrpc.client, sys; xmlrpc.client.ServerProxy('$ROS_MASTER_URI').getPid('/probe')" 2>/dev/null; then
    break
  fi
  sleep 0.1
done
timeout 300 "$@"
