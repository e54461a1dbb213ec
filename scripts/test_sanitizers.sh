#!/usr/bin/env bash
# Builds the library, the program and the tests with AddressSanitizer (leaks included) and
# UndefinedBehaviorSanitizer in ./build-asan and runs the test suite there. Any finding aborts
# the test that hit it. Extra arguments go to ctest, e.g. `-LE slow` to skip the long
# benchmark-data tests (CI runs them too). The Python module is left out: loaded into an
# uninstrumented interpreter it would need the sanitizer runtimes preloaded.
set -euo pipefail
cd "$(dirname "$0")/.."
# The node's ROS-free logic is tested here; ros/'s catkin packages are not built (they would
# need ROS 1 instrumented too).
flags="-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer"
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="$flags" \
  -DCMAKE_SHARED_LINKER_FLAGS="$flags" -DDSP_BUILD_BENCH=OFF -DDSP_INSTALL=OFF \
  -DDSP_BUILD_PYTHON=OFF -DDSP_BUILD_ROS_PACKAGES=OFF -DDSP_BROWSER_TESTS=OFF
cmake --build build-asan -j"$(nproc)"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
ctest --test-dir build-asan --output-on-failure -j"$(nproc)" "$@"
