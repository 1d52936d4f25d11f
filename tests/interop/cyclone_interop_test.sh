#!/usr/bin/env bash
# cyclone_interop: a client on Eclipse Cyclone DDS (tests/interop/cyclone_client.c)
# against armtwin's Fast DDS twin, on DDS domain 129:
#   1. it finds the twin and matches the twin's own endpoints;
#   2. a lockstep replay of a torque file gives arm_sim's states, byte for byte;
#   3. a constant joint torque it publishes is acknowledged by the twin, reported
#      in every state and changes the states;
#   4. hostile inputs are each rejected, and the twin serves the next valid step.
#
#   cyclone_interop_test.sh TWIN_SERVICE ARM_SIM CYCLONE_CLIENT WORK_DIR
#   cyclone_interop_test.sh --not-installed     # exits 77 (skipped) with the reason
set -euo pipefail

if [[ ${1:-} == --not-installed ]]; then
  echo "cyclone_interop: Cyclone DDS (cyclonedds-dev, cyclonedds-tools) is not installed: scripts/install-deps.sh installs it" >&2
  exit 77
fi
[[ $# -eq 4 ]] || { echo "usage: $0 TWIN_SERVICE ARM_SIM CYCLONE_CLIENT WORK_DIR" >&2; exit 2; }
twin_service=$1 arm_sim=$2 client=$3 dir=$4
domain=129
twin=cyclone0
# The twinctl test's initial state: away from the hanging pose, moving.
initial=(--q0 0.2,-1.1,0.4 --qd0 0.1,0,-0.3)
load=0,0.3,0

rm -rf "$dir"
mkdir -p "$dir"
# shellcheck source-path=SCRIPTDIR source=../../scripts/lib/procs.sh
source "$(dirname "${BASH_SOURCE[0]}")/../../scripts/lib/procs.sh"
# Every process this test starts stops with it, however it ends.
cleanup() {
  local status=$?
  procs_stop 5
  if [[ $status -ne 0 ]]; then
    echo "cyclone_interop: FAILED (exit $status); the twin's log, $dir/twin.log, ends:"
    tail -n 20 "$dir/twin.log" 2>/dev/null || true
  fi
  exit "$status"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

fail() { echo "cyclone_interop: FAILED: $*"; exit 1; }

# Runs the client with a bound of its own, below ctest's; its output goes to
# the terminal and to $dir/NAME.log.
run_client() {
  local name=$1; shift
  echo "+ cyclone_client $*"
  timeout --kill-after=5 60 "$client" "$@" --domain "$domain" --twin "$twin" 2>&1 | tee "$dir/$name.log"
  return "${PIPESTATUS[0]}"
}

# 300 periods of smooth torques (twinctl_test's), 17 significant digits.
awk 'BEGIN {
  print "tau1,tau2,tau3"
  for (k = 0; k < 300; ++k) {
    t = 0.01 * k
    printf "%.17g,%.17g,%.17g\n", 3e-4 * sin(2 * t), 0.2 + 0.14 * sin(3 * t), 0.05 + 0.02 * sin(5 * t)
  }
}' > "$dir/torques.csv"

procs_start "$dir/twin.log" "$twin_service" --domain "$domain" --twin "$twin"
twin_pid=$PROCS_PID

# 1-2. Found, matched, replayed: the same bytes as arm_sim's.
run_client replay replay --torques "$dir/torques.csv" --out "$dir/cyclone.csv" "${initial[@]}" \
  || fail "the replay over Cyclone DDS failed"
"$arm_sim" --torques "$dir/torques.csv" --out "$dir/sim.csv" "${initial[@]}" > "$dir/arm_sim.log" 2>&1 \
  || fail "arm_sim failed: $(cat "$dir/arm_sim.log")"
rows=$(wc -l < "$dir/cyclone.csv")
[[ $rows -eq 302 ]] || fail "the replay wrote $rows lines, not 302 (a header, the reset's state, 300 steps)"
cmp "$dir/cyclone.csv" "$dir/sim.csv" \
  || fail "the Cyclone DDS replay and arm_sim differ: $dir/cyclone.csv, $dir/sim.csv"
echo "cyclone_interop: the replay over Cyclone DDS equals arm_sim's, byte for byte ($rows lines)"

# 3. A disturbance: acknowledged, reported in every state, and acting.
run_client disturb disturb --id cyclone-load --joint-torque "$load" \
  || fail "the twin did not accept the disturbance"
run_client replay_disturbed replay --torques "$dir/torques.csv" --out "$dir/cyclone_disturbed.csv" "${initial[@]}" \
  --expect-disturbance "$load" || fail "the disturbed replay failed"
if cmp -s "$dir/cyclone_disturbed.csv" "$dir/sim.csv"; then
  fail "the disturbance did not act: the disturbed replay equals the undisturbed one"
fi
# The reset's state (line 2) is before any period, so it is the same.
[[ $(sed -n 2p "$dir/cyclone_disturbed.csv") == $(sed -n 2p "$dir/sim.csv") ]] \
  || fail "the disturbed replay starts from another state than the undisturbed one"
echo "cyclone_interop: the disturbance was acknowledged and acts"

# 4. Hostile inputs: each rejected, and the twin serves on.
run_client hostile hostile || fail "a hostile input was not handled as it must be"
kill -0 "$twin_pid" 2>/dev/null || fail "twin_service is no longer running"
echo "cyclone_interop: passed"
