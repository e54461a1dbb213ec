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
# The reason the configure step gave, or nothing (never an error: set -e and pipefail).
reason_for() {
  [ -n "$1" ] || return 0
  { grep -E -- "$1" "$configure_log" || true; } | head -n 1 | sed 's/^-- //'
}
count_of() {
  { ctest --test-dir build -N "$@" || true; } | sed -n 's/^Total Tests: //p'
}
skipped=()
for label in unit property integration slow stress python ros browser; do
  n="$(count_of -L "^${label}\$")"
  if [ "${n:-0}" -eq 0 ]; then
    reason="$(reason_for "${why[$label]}")"
    skipped+=("$label: ${reason:-no tests were configured}")
  fi
done
# The mine's page is registered by bench/ (it needs dsp_mine_gen): a browser label without it.
if [ "$(count_of -L '^browser$')" -gt 0 ] && [ "$(count_of -R '^browser\.mine$')" -eq 0 ]; then
  reason="$(reason_for 'Google Benchmark not found')"
  skipped+=("browser (the mine's page, browser.mine): ${reason:-bench/ is not built}")
fi
echo
if [ ${#skipped[@]} -eq 0 ]; then
  echo "test.sh: every label of the suite has its tests in this build (unit, property, integration, slow, stress, python, ros, browser)"
else
  echo "test.sh: labels skipped in this build (./scripts/setup.sh installs what they need):"
  for s in "${skipped[@]}"; do echo "  $s"; done
fi
exit "$status"
