#!/usr/bin/env bash
# A twin under a hostile flood: how much slower a legitimate evaluation runs
# and how much memory the twin takes, against the same evaluation without a
# flood, measured in the same run.
#
#   scripts/bench-flood.sh [--build-dir build] [--domain 143] [--rate 20000] [--seconds 30]
#
# Starts twin_service, runs `agent_service evaluate --controller pd
# --trajectory helix3d` over DDS three times calm, then starts flood_client
# (invalid commands, resets and disturbances at RATE samples/s for SECONDS)
# and runs the evaluation three times under it. Prints each evaluation's
# wall time, whether its trace equals the calm one byte for byte, the
# twin's resident set (VmRSS) before, at its peak during and after the
# flood, and the rejections the twin counted. Cleans up on every exit.
set -euo pipefail

build=build domain=143 rate=20000 seconds=30
while [[ $# -gt 0 ]]; do
  case "$1" in
    --build-dir) build=$2; shift 2 ;;
    --domain) domain=$2; shift 2 ;;
    --rate) rate=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    -h|--help) sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "bench-flood: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
bin=$build/bin
for exe in twin_service agent_service twinctl flood_client; do
  [[ -x $bin/$exe ]] || { echo "bench-flood: no $bin/$exe (build first)" >&2; exit 2; }
done
work=$(mktemp -d /tmp/bench-flood.XXXXXX)
# shellcheck source-path=SCRIPTDIR source=lib/procs.sh
source "$(dirname "$0")/lib/procs.sh"
trap 'procs_cleanup 10 "$work"' EXIT INT TERM

rss() { awk '/^VmRSS:/ {print $2}' "/proc/$1/status" 2>/dev/null || echo 0; }
evaluate() {  # NAME: one evaluation; prints its wall time in s
  local start end
  start=$(date +%s.%N)
  "$bin/agent_service" evaluate --controller pd --trajectory helix3d --domain "$domain" --timeout 30 \
    --out "$work/$1" >"$work/$1.log" 2>&1 || { echo "evaluation $1 failed:" >&2; tail -3 "$work/$1.log" >&2; exit 1; }
  end=$(date +%s.%N)
  awk -v a="$start" -v b="$end" 'BEGIN {printf "%.3f", b - a}'
}

procs_start "$work/twin.log" "$bin/twin_service" --domain "$domain"
twin=$PROCS_PID
"$bin/twinctl" wait --domain "$domain" --timeout 30 >/dev/null
echo "| run | evaluation wall time, s | trace equals the calm one |"
echo "| --- | --- | --- |"
calm=()
for i in 1 2 3; do
  t=$(evaluate "calm$i")
  calm+=("$t")
  same=$(cmp -s "$work/calm1/trace.csv" "$work/calm$i/trace.csv" && echo yes || echo NO)
  printf '| calm %d | %.2f | %s |\n' "$i" "$t" "$same"
done
before=$(rss "$twin")
procs_start "$work/flood.log" "$bin/flood_client" --domain "$domain" --rate "$rate" --seconds "$seconds"
flood=$PROCS_PID
peak=$before
( while kill -0 "$flood" 2>/dev/null; do r=$(rss "$twin"); echo "$r"; sleep 0.1; done ) >"$work/rss.txt" &
procs_track $!
sleep 2
flooded=()
for i in 1 2 3; do
  t=$(evaluate "flood$i")
  flooded+=("$t")
  same=$(cmp -s "$work/calm1/trace.csv" "$work/flood$i/trace.csv" && echo yes || echo NO)
  running=$(kill -0 "$flood" 2>/dev/null && echo "" || echo " (the flood had ended)")
  printf '| flooded %d | %.2f | %s%s |\n' "$i" "$t" "$same" "$running"
done
wait "$flood" || true
sleep 2
after=$(rss "$twin")
peak=$(sort -n "$work/rss.txt" | tail -1)
median() { armtwin_tools tables median "$@"; }
echo
echo "median evaluation: calm $(median "${calm[@]}") s, flooded $(median "${flooded[@]}") s," \
     "ratio $(awk -v a="$(median "${flooded[@]}")" -v b="$(median "${calm[@]}")" 'BEGIN {printf "%.2f", a / b}')"
echo "flood: $(cat "$work/flood.log")"
echo "twin resident set: before ${before} kB, peak during the flood ${peak:-$before} kB, after ${after} kB"
"$bin/twinctl" list --domain "$domain" --timeout 3 | grep -m1 "arm0" || true
