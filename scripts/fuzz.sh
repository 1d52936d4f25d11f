#!/usr/bin/env bash
# Builds the libFuzzer targets (fuzz/, clang-14 with ASan and UBSan) and runs
# each for a while on a copy of its seed corpus (fuzz/corpus/TARGET; the
# repository's corpus is never written). One line per target:
#   fuzz: NAME executions N ok
#   fuzz: NAME executions N crash ARTIFACT (log LOG)
# and a non-zero exit when any target crashed.
#   scripts/fuzz.sh                          # every target, 60 s each
#   scripts/fuzz.sh --seconds 600 yaml       # one target, ten minutes
#   scripts/fuzz.sh --build-dir build-fuzz --seconds 10
#   scripts/fuzz.sh --keep-going --seconds 600 checkpoint
# --keep-going fuzzes on past a crash (libFuzzer's -fork=1 -ignore_crashes=1)
# for the whole time, and counts the crash artifacts it kept.
# A crash is reproduced by running the target on its artifact:
#   build-fuzz/bin/fuzz_NAME ARTIFACT
# Exits 77 (skipped) when clang++-14 or libFuzzer's runtime is missing
# (scripts/install-deps.sh installs them). JOBS (default 2) builds.
set -euo pipefail
cd "$(dirname "$0")/.."

targets_all=(twin_samples checkpoint yaml csv twin_view_request)
seconds=60
build_dir=build-fuzz
jobs=${JOBS:-2}
keep_going=0
targets=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --seconds) seconds=${2:?--seconds needs a number}; shift 2 ;;
    --build-dir) build_dir=${2:?--build-dir needs a directory}; shift 2 ;;
    --keep-going) keep_going=1; shift ;;
    -h|--help) sed -n '2,17p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "fuzz.sh: unknown option '$1' (--seconds N, --build-dir DIR, --keep-going, targets)" >&2; exit 2 ;;
    *) targets+=("$1"); shift ;;
  esac
done
[[ $seconds =~ ^[1-9][0-9]*$ ]] || { echo "fuzz.sh: --seconds must be a positive whole number, got '$seconds'" >&2; exit 2; }
[[ ${#targets[@]} -gt 0 ]] || targets=("${targets_all[@]}")
for t in "${targets[@]}"; do
  [[ " ${targets_all[*]} " == *" $t "* ]] || { echo "fuzz.sh: unknown target '$t' (${targets_all[*]})" >&2; exit 2; }
done

# The toolchain: clang-14 and its libFuzzer runtime (libclang-rt-14-dev).
if ! command -v clang++-14 >/dev/null; then
  echo "fuzz.sh: skipped: clang++-14 is not installed (scripts/install-deps.sh)"
  exit 77
fi
if [[ ! -e $(clang++-14 -print-file-name=libclang_rt.fuzzer-x86_64.a) ]]; then
  echo "fuzz.sh: skipped: libFuzzer's runtime is not installed (libclang-rt-14-dev; scripts/install-deps.sh)"
  exit 77
fi

# Only the fuzz targets: the services and the tests are not built here. The
# log stays in the build directory; its end is shown when the build fails.
mkdir -p "$build_dir"
build_log=$build_dir/fuzz-build.log
if ! { cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=clang++-14 \
         -DARMTWIN_FUZZ=ON -DARMTWIN_BUILD_TESTS=OFF &&
       cmake --build "$build_dir" -j"$jobs" --target fuzz_all; } >"$build_log" 2>&1; then
  tail -n 40 "$build_log" >&2
  echo "fuzz.sh: the fuzz build failed (log $build_log)" >&2
  exit 1
fi

failed=0
for t in "${targets[@]}"; do
  run=$build_dir/fuzz-runs/$t
  rm -rf "$run"
  mkdir -p "$run/corpus" "$run/artifacts"
  cp fuzz/corpus/"$t"/* "$run/corpus/"
  log=$run/fuzz.log
  rc=0
  fork=()
  [[ $keep_going -eq 0 ]] || fork=(-fork=1 -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1)
  # -timeout: an input that takes this long is a finding (a hang). ASan's
  # and UBSan's reports abort, so libFuzzer keeps the input.
  "$build_dir/bin/fuzz_$t" -max_total_time="$seconds" -print_final_stats=1 -timeout=30 -rss_limit_mb=2048 \
    "${fork[@]}" -artifact_prefix="$run/artifacts/" "$run/corpus" >"$log" 2>&1 || rc=$?
  if [[ $keep_going -eq 0 ]]; then
    execs=$(sed -n 's/^stat::number_of_executed_units: *\([0-9]*\).*/\1/p' "$log" | tail -n 1)
  else
    # Fork mode's progress lines: "#EXECS: cov: ...", the last one the total.
    execs=$(sed -n 's/^#\([0-9]*\): cov:.*/\1/p' "$log" | tail -n 1)
  fi
  artifacts=$(find "$run/artifacts" -type f | sort)
  if [[ $rc -eq 0 && -z $artifacts ]]; then
    echo "fuzz: $t executions ${execs:-0} ok"
  elif [[ $keep_going -eq 1 && -n $artifacts ]]; then
    echo "fuzz: $t executions ${execs:-0} crash $(echo "$artifacts" | wc -l) artifacts in $run/artifacts (log $log)"
    failed=1
  else
    first=$(echo "$artifacts" | head -n 1)
    echo "fuzz: $t executions ${execs:-0} crash ${first:-"(no artifact, exit $rc)"} (log $log)"
    failed=1
  fi
done
exit "$failed"
