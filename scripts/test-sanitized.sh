#!/usr/bin/env bash
# Builds the project with AddressSanitizer and UndefinedBehaviorSanitizer
# (-DARMTWIN_SANITIZE=address,undefined) in a build directory of its own and
# runs the ctest tests of the given labels there. It fails on a failing test
# and on any sanitizer report, also one from a process whose exit status a
# test does not look at (a service it stopped): every report goes to a file
# under BUILD_DIR/sanitizer/, and the reports found are printed.
#   scripts/test-sanitized.sh                        # build-asan, label unit
#   scripts/test-sanitized.sh --labels dds           # the DDS tests (long)
#   scripts/test-sanitized.sh --build-dir build-asan --labels 'unit|dds'
# --labels is ctest's -L regular expression. JOBS (default 2) builds and
# runs tests.
set -euo pipefail
cd "$(dirname "$0")/.."

build_dir=build-asan
labels=unit
jobs=${JOBS:-2}
while [[ $# -gt 0 ]]; do
  case "$1" in
    --build-dir) build_dir=${2:?--build-dir needs a directory}; shift 2 ;;
    --labels) labels=${2:?--labels needs a ctest label expression}; shift 2 ;;
    -h|--help) sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "test-sanitized.sh: unknown option '$1' (--build-dir DIR, --labels LABELS)" >&2; exit 2 ;;
  esac
done

cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release -DARMTWIN_BUILD_TESTS=ON -DARMTWIN_SANITIZE=address,undefined
cmake --build "$build_dir" -j"$jobs"

reports=$(cd "$build_dir" && pwd)/sanitizer
rm -rf "$reports"
mkdir -p "$reports"
# Third-party leaks LeakSanitizer is told to ignore, each with its reason.
suppressions=$(pwd)/scripts/lsan.supp
# Fast DDS 2.9.1 fails ASan's new-delete-type-mismatch check in its own code
# when a participant is deleted (tests/CMakeLists.txt): the check is off
# unless only the unit tests, which run no DDS, are run.
asan_dds=""
[[ $labels == unit ]] || asan_dds=":new_delete_type_mismatch=0"
# log_path: one file per process that reported (asan.PID, ubsan.PID).
export ASAN_OPTIONS="log_path=$reports/asan:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1$asan_dds${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export LSAN_OPTIONS="suppressions=$suppressions:print_suppressions=0${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
export UBSAN_OPTIONS="log_path=$reports/ubsan:print_stacktrace=1:halt_on_error=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"

rc=0
ctest --test-dir "$build_dir" -L "$labels" -j"$jobs" --output-on-failure || rc=$?
found=$(find "$reports" -type f | sort)
if [[ -n $found ]]; then
  for f in $found; do
    echo "=== $f"
    cat "$f"
  done
  echo "test-sanitized.sh: $(echo "$found" | wc -l) sanitizer report(s) under $reports" >&2
  rc=1
fi
if [[ $rc -eq 0 ]]; then
  echo "test-sanitized.sh: the tests labelled '$labels' pass under ASan and UBSan, no report"
fi
exit "$rc"
