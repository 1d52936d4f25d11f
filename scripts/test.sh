#!/usr/bin/env bash
# Installs what is missing, configures, builds (Release, tests on) and runs
# the whole test suite, then the same suite and a composed train-and-evaluate
# run in containers (docker/test-in-container.sh). Works as root on a fresh
# Debian 12 machine.
#   scripts/test.sh                   # everything this machine can run
#   scripts/test.sh --containers      # everything; fail if containers cannot run here
#   scripts/test.sh --no-containers   # the native suite only
#   BUILD_DIR=build-x JOBS=2 scripts/test.sh
#   ARMTWIN_CI_SANITIZE=0 ARMTWIN_CI_FUZZ=0 scripts/test.sh   # without the two steps below
# After the native suite come the unit tests built with ASan and UBSan
# (scripts/test-sanitized.sh, build-asan/) and ten seconds of each fuzz
# target (scripts/fuzz.sh, build-fuzz/); docs/testing.md says what each costs.
# By default the container part runs where containers can: that is tried, not
# guessed (docker/test-in-container.sh --probe: mount in a mount namespace,
# debootstrap's device-node and exec check, the engine running a container).
# Where they cannot, e.g. inside an unprivileged container, it says so in one
# line and runs the native suite alone, exiting with its result.
set -euo pipefail
cd "$(dirname "$0")/.."

build_dir=${BUILD_DIR:-build}
jobs=${JOBS:-2}
containers=auto  # auto: where they can run; on: required; off: never
for arg in "$@"; do
  case "$arg" in
    --containers) containers=on ;;
    --no-containers) containers=off ;;
    *) echo "test.sh: unknown option '$arg' (--containers or --no-containers)" >&2; exit 2 ;;
  esac
done

# Probes whether containers run here; on "no", drops the container part
# (auto) or stops (on). Returns 3 when no engine is installed yet.
probe_containers() {
  local line rc=0
  line=$(docker/test-in-container.sh --probe) || rc=$?
  line=${line#test-in-container: containers here: }
  case $rc in
    0|3) return "$rc" ;;
    *)
      if [[ $containers == on ]]; then
        echo "test.sh: --containers, but this machine cannot run containers: ${line#no: }" >&2
        exit 1
      fi
      echo "test.sh: this machine cannot run containers (${line#no: }); running the native suite alone (--containers to require them)"
      containers=off
      ;;
  esac
}

probe=0
if [[ $containers != off ]]; then probe_containers || probe=$?; fi
if [[ $containers != off ]]; then scripts/install-deps.sh --containers; else scripts/install-deps.sh; fi
# No engine was installed before: try again with the one just installed.
if [[ $containers != off && $probe -eq 3 ]]; then
  probe=0
  probe_containers || probe=$?
  if [[ $probe -eq 3 ]]; then
    [[ $containers == auto ]] || { echo "test.sh: --containers, but no container engine is installed" >&2; exit 1; }
    echo "test.sh: no container engine after scripts/install-deps.sh --containers; running the native suite alone"
    containers=off
  fi
fi
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release -DARMTWIN_BUILD_TESTS=ON
cmake --build "$build_dir" -j"$jobs"
ctest --test-dir "$build_dir" -j"$jobs" --output-on-failure
if [[ ${ARMTWIN_CI_SANITIZE:-1} != 0 ]]; then
  JOBS=$jobs scripts/test-sanitized.sh --build-dir build-asan --labels unit
fi
if [[ ${ARMTWIN_CI_FUZZ:-1} != 0 ]]; then
  # 77: no clang or libFuzzer here, which fuzz.sh has said in one line.
  rc=0
  JOBS=$jobs scripts/fuzz.sh --build-dir build-fuzz --seconds 10 || rc=$?
  if [[ $rc -ne 0 && $rc -ne 77 ]]; then exit "$rc"; fi
fi
if [[ $containers != off ]]; then JOBS=$jobs docker/test-in-container.sh; fi
