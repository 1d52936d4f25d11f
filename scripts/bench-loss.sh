#!/usr/bin/env bash
# Lockstep through packet loss: what a lost datagram costs a replay.
#
# The twin and the client on two "hosts", network namespaces joined by one
# veth pair (scripts/lossy_link.sh, as tests/scripts/loss_test.sh), DDS on
# UDPv4 only, discovery by multicast over the link; each host drops a random
# fraction P of the datagrams it receives from the link (iptables -m
# statistic), discovery included:
#   twin   10.233.0.1  twin_service armL (domain 135)
#   agent  10.233.0.2  twinctl wait, then twinctl replay of a torque file
# For each P (0 first, always measured) the twin is started afresh under that
# loss, then --runs times: a fresh client finds the twin (twinctl wait, timed)
# and a fresh client replays --steps steps in lockstep (twinctl replay, timed
# from its start to its exit: discovery, the reset and every step). Every
# replay must equal arm_sim's bit for bit, or the benchmark fails.
# Prints a markdown table: per P, the median and worst wall time of a replay,
# their ratios to P = 0's median, the median time to find the twin (a
# replay's own discovery costs about as much), and the fraction of datagrams
# the link dropped (iptables counters).
# Every process, namespace, link and iptables rule is gone afterwards, also
# on failure or Ctrl-C.
#
# Usage: scripts/bench-loss.sh [--bin DIR] [--losses "0 0.05 0.10 0.20"]
#          [--runs 5] [--steps 1000] [--out DIR]
#   --bin     the twin_service, twinctl and arm_sim to run (default build/bin)
#   --losses  the drop probabilities, each in [0, 1)
#   --runs    replays per P
#   --steps   control steps per replay
#   --out     where the raw times (times.csv), the table (table.md) and the
#             logs go (default runs/bench-loss)
# Needs root, iproute2 (ip netns) and iptables; exits 77 without them.
set -uo pipefail
export LC_ALL=C

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bin=$root/build/bin
out=$root/runs/bench-loss
losses="0 0.05 0.10 0.20"
runs=5
steps=1000
domain=135
timeout=60  # s: for the twin to answer, and for each state

usage() { sed -n '/^# Usage:/,/^# Needs root/p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }
while [[ $# -gt 0 ]]; do
  case $1 in
    --bin) bin=$2; shift 2 ;;
    --losses) losses=$2; shift 2 ;;
    --runs) runs=$2; shift 2 ;;
    --steps) steps=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    -h | --help) usage; exit 0 ;;
    *) echo "bench-loss: unknown option '$1'" >&2; usage >&2; exit 1 ;;
  esac
done

[[ $runs =~ ^[1-9][0-9]*$ ]] || { echo "bench-loss: --runs must be a positive integer, not '$runs'" >&2; exit 1; }
[[ $steps =~ ^[1-9][0-9]*$ ]] || { echo "bench-loss: --steps must be a positive integer, not '$steps'" >&2; exit 1; }
measured=(0)
for p in $losses; do
  [[ $p =~ ^(0|0?\.[0-9]+)$ ]] || { echo "bench-loss: a loss is a probability in [0, 1), not '$p'" >&2; exit 1; }
  awk -v p="$p" 'BEGIN { exit !(p > 0) }' && measured+=("$p")
done
if [[ $(id -u) -ne 0 ]] || ! command -v ip >/dev/null || ! command -v iptables >/dev/null; then
  echo "SKIP: needs root, iproute2 (ip netns) and iptables"
  exit 77
fi
bin=$(cd "$bin" && pwd) || exit 1
for exe in twin_service twinctl arm_sim; do
  [[ -x $bin/$exe ]] || { echo "bench-loss: no $bin/$exe" >&2; exit 1; }
done
mkdir -p "$out" && out=$(cd "$out" && pwd) || exit 1
rm -rf "$out/logs" && mkdir -p "$out/logs"

# shellcheck source-path=SCRIPTDIR source=lossy_link.sh
source "$root/scripts/lossy_link.sh"
LINK_TAG=lossb$$
link_sweep lossb
on_exit() {
  link_down
  procs_stop 3
  local left
  left=$(link_left)
  [[ -z $left ]] || echo "bench-loss: left behind: $left" >&2
}
trap on_exit EXIT
trap 'echo "bench-loss: interrupted" >&2; exit 130' INT TERM

link_up 2>"$out/logs/link.err" || { echo "bench-loss: cannot build the link: $(tail -n 1 "$out/logs/link.err")" >&2; exit 1; }

# timed VAR LOG CMD...: procs_run LOG CMD... (a signal is handled at once),
# its wall time in seconds into VAR; non-zero if CMD failed.
timed() {
  local var=$1 t0 t1 rc=0
  shift
  t0=$EPOCHREALTIME
  procs_run "$@" || rc=$?
  t1=$EPOCHREALTIME
  printf -v "$var" '%.3f' "$(awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }')"
  return $rc
}

awk -v n="$steps" 'BEGIN {
  print "tau1,tau2,tau3"
  for (k = 0; k < n; k++) {
    t = 0.01 * k
    printf "%.17g,%.17g,%.17g\n", 3e-4 * sin(2 * t), 0.2 + 0.14 * sin(3 * t), 0.05 + 0.02 * sin(5 * t)
  }
}' >"$out/logs/torques.csv"
"$bin/arm_sim" --torques "$out/logs/torques.csv" --out "$out/logs/sim.csv" >"$out/logs/sim.log" 2>&1 ||
  { echo "bench-loss: arm_sim failed: $(tail -n 1 "$out/logs/sim.log")" >&2; exit 1; }

echo "loss,run,find_s,replay_s" >"$out/times.csv"
find_s="" replay_s=""
drops=()  # P:RECEIVED:DROPPED, the link's counts while P was measured
for p in "${measured[@]}"; do
  link_loss "$p" || { echo "bench-loss: cannot set the loss to $p" >&2; exit 1; }
  ip netns exec "$(link_ns twin)" env ARMTWIN_TRANSPORT=udp "$bin/twin_service" --twin armL --domain $domain \
    >"$out/logs/twin_$p.log" 2>&1 &
  for ((run = 1; run <= runs; run++)); do
    log=$out/logs/${p}_$run
    timed find_s "$log.wait.log" link_exec agent "$bin/twinctl" wait --twin armL --domain $domain \
      --timeout $timeout || { echo "bench-loss: P=$p: the twin did not answer: $(tail -n 1 "$log.wait.log")" >&2; exit 1; }
    timed replay_s "$log.replay.log" link_exec agent "$bin/twinctl" replay --twin armL --domain $domain \
      --timeout $timeout --torques "$out/logs/torques.csv" --out "$log.csv" ||
      { echo "bench-loss: P=$p: replay $run failed: $(tail -n 1 "$log.replay.log")" >&2; exit 1; }
    cmp -s "$log.csv" "$out/logs/sim.csv" ||
      { echo "bench-loss: P=$p: replay $run differs from arm_sim's ($log.csv)" >&2; exit 1; }
    rm -f "$log.csv"
    echo "$p,$run,$find_s,$replay_s" >>"$out/times.csv"
    echo "bench-loss: P=$p run $run: found in $find_s s, replayed $steps steps in $replay_s s" >&2
  done
  read -r received dropped < <(link_counts)
  drops+=("$p:$received:$dropped")
  link_stop
done

armtwin_tools loss_bench "$out/times.csv" --runs "$runs" --steps "$steps" "${drops[@]}" >"$out/table.md"
cat "$out/table.md"
