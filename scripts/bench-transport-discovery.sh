#!/usr/bin/env bash
# How often a fresh client fails to reach its twin when many participants
# start and stop together on one host, per DDS transport.
#
# Starts --twins twin_service processes (arm0, arm1, ...) on --domain, then
# --rounds times starts one `twinctl replay` per twin, all at once, and
# counts the replays that fail (each has --timeout seconds to find its
# twin and drive it 20 periods). Prints one line per failure and a summary:
#
#   transport builtin: 5 of 160 replays failed (3.1 %)
#
# Usage: scripts/bench-transport-discovery.sh [--transport default|udp|shm|builtin]
#          [--twins 8] [--rounds 20] [--domain 229] [--timeout 10] [--build build]
set -euo pipefail

transport=default
twins=8
rounds=20
domain=229
timeout=10
build=build
while [[ $# -gt 0 ]]; do
  case "$1" in
    --transport) transport="$2"; shift 2 ;;
    --twins) twins="$2"; shift 2 ;;
    --rounds) rounds="$2"; shift 2 ;;
    --domain) domain="$2"; shift 2 ;;
    --timeout) timeout="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    -h|--help) sed -n '2,15p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "bench-transport-discovery: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
bin="$build/bin"
for tool in twin_service twinctl; do
  [[ -x "$bin/$tool" ]] || { echo "bench-transport-discovery: no $bin/$tool (build first)" >&2; exit 2; }
done
export ARMTWIN_TRANSPORT="$transport"

work="$(mktemp -d -t armtwin-transport.XXXXXX)"
# shellcheck source-path=SCRIPTDIR source=lib/procs.sh
source "$(dirname "$0")/lib/procs.sh"
trap 'procs_cleanup 10 "$work"' EXIT

{
  echo "tau1,tau2,tau3"
  for _ in $(seq 1 20); do echo "0.1,0.2,0.3"; done
} > "$work/torques.csv"

for k in $(seq 0 $((twins - 1))); do
  procs_start "$work/twin$k.log" "$bin/twin_service" --twin "arm$k" --domain "$domain"
done
# Every twin up (over the same transport) before the rounds start.
for k in $(seq 0 $((twins - 1))); do
  "$bin/twinctl" wait --twin "arm$k" --domain "$domain" --timeout 60 > /dev/null
done

failed=0
total=0
for r in $(seq 1 "$rounds"); do
  clients=()
  for k in $(seq 0 $((twins - 1))); do
    "$bin/twinctl" replay --twin "arm$k" --domain "$domain" --timeout "$timeout" \
      --torques "$work/torques.csv" --out "$work/out$k.csv" > "$work/replay$k.log" 2>&1 &
    clients+=($!)
  done
  for k in $(seq 0 $((twins - 1))); do
    total=$((total + 1))
    if ! wait "${clients[$k]}"; then
      failed=$((failed + 1))
      echo "round $r, arm$k: $(grep -m1 'twinctl:' "$work/replay$k.log" || tail -1 "$work/replay$k.log")"
    fi
  done
done
awk -v t="$transport" -v f="$failed" -v n="$total" \
  'BEGIN { printf "transport %s: %d of %d replays failed (%.1f %%)\n", t, f, n, 100 * f / n }'
