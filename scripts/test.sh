#!/usr/bin/env bash
# Installs what is missing, configures, builds (Release, tests on) and runs
# the whole test suite, then the same suite and a composed train-and-evaluate
# run in containers (docker/test-in-container.sh). Works as root on a fresh
# Debian 12 machine.
#   scripts/test.sh                   # everything
#   scripts/test.sh --no-containers   # the native suite only
#   BUILD_DIR=build-x JOBS=2 scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."

build_dir=${BUILD_DIR:-build}
jobs=${JOBS:-2}
containers=1
for arg in "$@"; do
  case "$arg" in
    --no-containers) containers=0 ;;
    *) echo "test.sh: unknown option '$arg' (--no-containers is the only one)" >&2; exit 2 ;;
  esac
done

if [[ $containers -eq 1 ]]; then scripts/install-deps.sh --containers; else scripts/install-deps.sh; fi
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release -DARMTWIN_BUILD_TESTS=ON
cmake --build "$build_dir" -j"$jobs"
ctest --test-dir "$build_dir" -j"$jobs" --output-on-failure
if [[ $containers -eq 1 ]]; then JOBS=$jobs docker/test-in-container.sh; fi
