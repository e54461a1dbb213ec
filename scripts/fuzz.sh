#!/usr/bin/env bash
# Fuzzes the readers of dsp::io with libFuzzer (clang, ASan + UBSan).
#
# Usage: scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]
#   SECONDS_PER_TARGET  how long each target runs (-max_total_time), default 60
#   TARGET              movingai_map movingai_3dmap ros_yaml ros_pgm ros_map octomap
#                       octomap_message queries movingai_scen movingai_3dscen updates path_lines
#                       (default: all of them)
#
# Configures and builds ./build-fuzz, then runs the targets one after the other (one fuzzer
# process at a time). Each target's corpus starts from the shipped files of tests/data, the small
# seeds of tests/fuzz/seeds/<target>/ and the kept regressions, and grows in
# build-fuzz/corpus/<target>/ (not in git). An input that crashes, leaks, hangs or runs out of
# memory is copied to tests/fuzz/regressions/<target>/ as <kind>-<what>-<hash>, where
# tests/io/fuzz_regression_test.cpp replays it. Logs: build-fuzz/fuzz-logs/; one line per run is
# appended to build-fuzz/fuzz-history.tsv (date, target, seconds, executions, corpus files,
# result). Exits 1 when a target found something, 2 on a usage error.
#
# Environment: DSP_FUZZ_JOBS (build parallelism, default 2), DSP_FUZZ_MAX_LEN (overrides each
# target's largest input), DSP_FUZZ_ARGS (more libFuzzer flags, e.g. "-jobs=2 -workers=2").
set -euo pipefail
cd "$(dirname "$0")/.."

all_targets=(movingai_map movingai_3dmap ros_yaml ros_pgm ros_map octomap octomap_message queries
  movingai_scen movingai_3dscen updates path_lines)

usage() {
  sed -n '4,9p' "$0" | sed 's/^# \{0,1\}//' >&2
  exit 2
}

seconds=60
if [[ $# -gt 0 ]]; then
  [[ $1 =~ ^[0-9]+$ && $1 -gt 0 ]] || { echo "fuzz.sh: bad SECONDS_PER_TARGET '$1'" >&2; usage; }
  seconds=$1
  shift
fi
targets=("$@")
[[ ${#targets[@]} -gt 0 ]] || targets=("${all_targets[@]}")
for t in "${targets[@]}"; do
  [[ " ${all_targets[*]} " == *" $t "* ]] || { echo "fuzz.sh: unknown target '$t'" >&2; usage; }
done

# Shipped files each target starts from (globs under tests/data).
seed_globs() {
  case $1 in
    movingai_map) echo "tests/data/movingai/2d/*.map" ;;
    movingai_3dmap) echo "tests/data/movingai/3d/*.3dmap" ;;
    ros_yaml) echo "tests/data/rosmap/*.yaml" ;;
    ros_pgm) echo "tests/data/rosmap/*.pgm" ;;
    octomap) echo "tests/data/octomap/*.bt tests/data/octomap/*.ot" ;;
    movingai_scen) echo "tests/data/movingai/2d/*.scen" ;;
    movingai_3dscen) echo "tests/data/movingai/3d/*.3dscen" ;;
    *) echo "" ;;
  esac
}

# Largest input libFuzzer makes (bigger seeds are cut to it): enough for every structure of the
# format, small enough to keep thousands of runs per second.
max_len() {
  case $1 in
    octomap | octomap_message) echo 16384 ;;
    ros_pgm | ros_map) echo 8192 ;;
    *) echo 4096 ;;
  esac
}

build=build-fuzz
cmake -S . -B "$build" -DCMAKE_CXX_COMPILER=clang++ -DDSP_BUILD_FUZZ=ON -DDSP_BUILD_TESTS=OFF \
  -DDSP_BUILD_APP=OFF -DDSP_BUILD_BENCH=OFF -DDSP_INSTALL=OFF >/dev/null
build_targets=()
for t in "${targets[@]}"; do build_targets+=("${t}_fuzz"); done
cmake --build "$build" -j"${DSP_FUZZ_JOBS:-2}" --target "${build_targets[@]}"

mkdir -p "$build/fuzz-logs"
history="$build/fuzz-history.tsv"
[[ -f $history ]] || printf 'date\ttarget\tseconds\texecutions\tcorpus\tresult\n' >"$history"

# A file-name-safe, lower-case slug of "$*", at most 60 characters.
slug() {
  printf '%s' "$*" | tr 'A-Z' 'a-z' | tr -c 'a-z0-9_.' '-' | tr -s '-' | sed 's/^-//; s/-$//' |
    cut -c1-60 | sed 's/-$//'
}

# What the log of a failed run says went wrong, as a slug ("" when it says nothing useful).
describe_failure() {
  local log=$1 line
  if line=$(grep -m1 'contract violated:' "$log"); then
    slug "violation ${line#*contract violated: }" | cut -c1-50
  elif line=$(grep -m1 'runtime error:' "$log"); then
    # UBSan: "src/io/x.cpp:12:3: runtime error: signed integer overflow: ..."
    local where=${line%%: runtime error:*} what=${line#*runtime error: }
    slug "ub $(basename "${where%%:*}") ${what%%:*}"
  elif line=$(grep -m1 '^SUMMARY: AddressSanitizer:' "$log"); then
    if [[ $line == *leaked* ]]; then
      local in
      in=$(grep -m1 -A12 'Direct leak' "$log" | grep -m1 -o ' in dsp::[A-Za-z_:]*' || true)
      slug "leak ${in# in }"
    else
      # "SUMMARY: AddressSanitizer: heap-buffer-overflow /path/f.cpp:1:2 in ns::func(args)"
      # becomes "heap-buffer-overflow-f.cpp-1-func".
      local rest=${line#SUMMARY: AddressSanitizer: } where="" func=""
      if [[ $rest == *" in "* ]]; then
        func=${rest##* in }
        func=${func//(anonymous namespace)::/}
        func=${func%%(*}
        func=${func%%\[*}  # "[abi:cxx11]"
        func=${func##*::}
      fi
      where=${rest#* }
      where=${where%% in *}
      if [[ $where == */*:* ]]; then
        where="$(basename "${where%%:*}") $(cut -d: -f2 <<<"$where")"
      elif [[ $where == "("*")" ]]; then  # "(/lib/libx.so+0x12)": the module
        where=$(basename "${where%%+*}")
      fi
      slug "${rest%% *} ${where} ${func}"
    fi
  elif grep -q 'ERROR: libFuzzer: out-of-memory' "$log"; then
    slug "out-of-memory $(grep -m1 -o 'malloc([0-9]*)' "$log" || true)"
  elif grep -q 'ERROR: libFuzzer: timeout' "$log"; then
    echo "timeout"
  elif grep -q 'ERROR: libFuzzer: deadly signal' "$log"; then
    echo "deadly-signal"
  fi
}

found=0
summary=()
for t in "${targets[@]}"; do
  corpus="$build/corpus/$t"
  seeds="$build/seeds/$t"
  artifacts="$build/artifacts/$t"
  regressions="tests/fuzz/regressions/$t"
  log="$build/fuzz-logs/$t-$(date +%Y%m%d-%H%M%S).log"
  rm -rf "$seeds" "$artifacts"
  mkdir -p "$corpus" "$seeds" "$artifacts"
  for f in $(seed_globs "$t") tests/fuzz/seeds/"$t"/* "$regressions"/*; do
    [[ -f $f ]] && cp "$f" "$seeds/"
  done

  echo "== $t: ${seconds}s (log: $log)"
  start=$SECONDS
  status=0
  # -timeout: one input taking 10 s is a hang. -malloc_limit_mb: the fuzz targets cap grids at
  # 1 MiB, so one allocation of 256 MiB means a size taken from the input unchecked.
  # shellcheck disable=SC2086
  "$build/tests/fuzz/${t}_fuzz" -max_total_time="$seconds" -max_len="${DSP_FUZZ_MAX_LEN:-$(max_len "$t")}" \
    -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=256 -print_final_stats=1 \
    -artifact_prefix="$artifacts/" ${DSP_FUZZ_ARGS:-} "$corpus" "$seeds" >"$log" 2>&1 || status=$?
  elapsed=$((SECONDS - start))

  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | tail -1 | grep -o '[0-9]*$' || true)
  [[ -n $execs ]] || execs=$(grep -o '^#[0-9]*' "$log" | tail -1 | tr -d '#' || true)
  corpus_files=$(find "$corpus" -type f | wc -l)

  result=ok
  shopt -s nullglob
  kept=()
  for a in "$artifacts"/crash-* "$artifacts"/leak-* "$artifacts"/timeout-* "$artifacts"/oom-*; do
    base=$(basename "$a")
    kind=${base%%-*}
    hash=${base#*-}
    what=$(describe_failure "$log")
    [[ $what == "$kind" ]] && what=""  # "timeout-<hash>", not "timeout-timeout-<hash>"
    name="$kind${what:+-$what}-${hash:0:12}"
    mkdir -p "$regressions"
    cp "$a" "$regressions/$name"
    kept+=("$regressions/$name")
  done
  shopt -u nullglob
  if [[ ${#kept[@]} -gt 0 ]]; then
    result="FOUND ${kept[*]}"
    found=1
  elif [[ $status -ne 0 ]]; then
    result="FAILED (exit $status, no input saved; see $log)"
    found=1
  fi
  printf '%s\t%s\t%s\t%s\t%s\t%s\n' "$(date -Iseconds)" "$t" "$elapsed" "${execs:-?}" \
    "$corpus_files" "$result" >>"$history"
  summary+=("$(printf '%-16s %6ss %12s runs %6s corpus  %s' "$t" "$elapsed" "${execs:-?}" \
    "$corpus_files" "$result")")
  echo "${summary[-1]}"
done

echo
echo "== summary (all runs so far: $history)"
printf '%s\n' "${summary[@]}"
exit "$found"
