#!/usr/bin/env bash
# Builds everything in ./build and runs the whole test suite (ctest; extra arguments go to ctest,
# e.g. -L unit). At its end it says which labels of the suite had no tests in this build, and
# why (what the configure step found missing; ./scripts/setup.sh installs it).
set -euo pipefail
cd "$(dirname "$0")/.."
configure_log="$(mktemp)"
trap 'rm -f "$configure_log"' EXIT
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release | tee "$configure_log"
cmake --build build -j"$(nproc)"
status=0
ctest --test-dir build --output-on-failure -j"$(nproc)" "$@" || status=$?

# Every label of the suite, and the configure step's line that says why it may be missing.
declare -A why=(
  [unit]=''
  [property]=''
  [integration]=''
  [slow]=''
  [stress]='Google Benchmark not found'
  [python]='Python (tests|bindings) skipped'
  [ros]='ROS 1 not found|ros/ \(dsp_node\) not built'
  [browser]='Browser tests skipped'
)
skipped=()
for label in unit property integration slow stress python ros browser; do
  n="$(ctest --test-dir build -N -L "^${label}\$" | sed -n 's/^Total Tests: //p')"
  if [ "${n:-0}" -eq 0 ]; then
    reason=''
    [ -n "${why[$label]}" ] && reason="$(grep -E -- "${why[$label]}" "$configure_log" | head -1 |
                                         sed 's/^-- //')"
    skipped+=("$label: ${reason:-no tests were configured}")
  fi
done
if ! ctest --test-dir build -N | grep -q 'browser.mine' && [ "$(ctest --test-dir build -N -L '^browser$' |
    sed -n 's/^Total Tests: //p')" -gt 0 ]; then
  skipped+=("browser (the mine's page, browser.mine): $(grep -E 'Google Benchmark not found' \
    "$configure_log" | head -1 | sed 's/^-- //')")
fi
echo
if [ ${#skipped[@]} -eq 0 ]; then
  echo "test.sh: every label of the suite has its tests in this build (unit, property, integration, slow, stress, python, ros, browser)"
else
  echo "test.sh: labels skipped in this build (./scripts/setup.sh installs what they need):"
  for s in "${skipped[@]}"; do echo "  $s"; done
fi
exit "$status"
