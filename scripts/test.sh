#!/usr/bin/env bash
# Installs what is missing, configures, builds (Release, tests on) and runs
# the whole test suite. Works as root on a fresh Debian 12 machine.
#   scripts/test.sh            # everything
#   BUILD_DIR=build-x scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."

build_dir=${BUILD_DIR:-build}
jobs=${JOBS:-2}

scripts/install-deps.sh
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release -DARMTWIN_BUILD_TESTS=ON
cmake --build "$build_dir" -j"$jobs"
ctest --test-dir "$build_dir" -j"$jobs" --output-on-failure
