#!/usr/bin/env bash
# Lockstep through packet loss: two "hosts", network namespaces joined by one
# veth pair (scripts/lossy_link.sh), DDS on UDPv4 only, discovery by
# multicast over the link:
#   twin   10.233.0.1  twin_service armR (domain 134) and armT (domain 135)
#   agent  10.233.0.2  twinctl replay (armR), agent_service train (armT)
# Each host drops a random fraction P of the datagrams it receives from the
# link (iptables -m statistic), so both directions lose P of everything,
# discovery included. For each P in 0, 0.05, 0.10, 0.20 the twins are started
# afresh under that loss and
#   - a lockstep replay of a torque file over DDS equals arm_sim's, byte for
#     byte;
#   - a short training over DDS equals the same training in-process (which
#     the suite shows is the DDS one without loss) byte for byte: policy.ckpt,
#     checkpoint.ckpt, stages.json and metrics.csv but for its two wall-time
#     columns;
#   - for P > 0 the link did drop datagrams (the iptables counters).
# Discovery, the replay and the training are timed and printed, not judged.
# Every process, namespace, link and iptables rule is gone afterwards, also
# on failure or a signal; a run killed outright leaves its namespaces, which
# the next run removes.
# Needs root, iproute2 (ip netns) and iptables; exits 77 (ctest: skipped)
# where they are missing or a namespace cannot be made.
# Usage: loss_test.sh BUILD_DIR
set -uo pipefail

build_dir=$(cd "$1" && pwd)
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
bin=$build_dir/bin
replay_domain=134
train_domain=135
losses=(0 0.05 0.10 0.20)
replay_steps=300
timeout=60  # s: for a twin to answer, and for each state; generous, so that a slow run fails by its bytes, not its clock

if [[ $(id -u) -ne 0 ]] || ! command -v ip >/dev/null || ! command -v iptables >/dev/null; then
  echo "SKIP: needs root, iproute2 (ip netns) and iptables"
  exit 77
fi

# shellcheck source-path=SCRIPTDIR source=../../scripts/lossy_link.sh
source "$root/scripts/lossy_link.sh"
LINK_TAG=loss$$
link_sweep loss
work=$(mktemp -d "${TMPDIR:-/tmp}/loss_test.XXXXXX")
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }

cleanup() {
  link_down
  procs_cleanup 3 "$work"
}
trap cleanup EXIT
trap 'echo "loss_test: interrupted" >&2; exit 130' INT
trap 'echo "loss_test: terminated" >&2; exit 143' TERM

if ! link_up 2>"$work/link.err"; then
  echo "SKIP: cannot build the lossy link here (ip netns, veth, iptables statistic): $(tail -n 1 "$work/link.err")"
  exit 77
fi

now() { date +%s.%N; }
seconds() { awk -v a="$1" -v b="$2" 'BEGIN {printf "%.2f", b - a}'; }
# metrics.csv without its wall-time columns (11 and 12)
learning_columns() { cut -d, -f1-10,13- "$1"; }

# --- the references, on this host without DDS ---------------------------------
awk -v n=$replay_steps 'BEGIN {
  print "tau1,tau2,tau3"
  for (k = 0; k < n; k++) {
    t = 0.01 * k
    printf "%.17g,%.17g,%.17g\n", 3e-4 * sin(2 * t), 0.2 + 0.14 * sin(3 * t), 0.05 + 0.02 * sin(5 * t)
  }
}' >"$work/torques.csv"
initial=(--q0 "0.2,-1.1,0.4" --qd0 "0.1,0,-0.3")
"$bin/arm_sim" --torques "$work/torques.csv" --out "$work/sim.csv" "${initial[@]}" >"$work/sim.log" 2>&1 ||
  { fail "arm_sim failed"; cat "$work/sim.log" >&2; }
[[ $(wc -l <"$work/sim.csv") -eq $((replay_steps + 2)) ]] || fail "arm_sim wrote $(wc -l <"$work/sim.csv") lines"

# A short training whose arm limits are out of reach (every episode runs to
# its end): one file configures the twin and the agent. The warm-up is
# shorter than the first episode, so the networks learn from the states
# that crossed the link.
cat >"$work/train.yaml" <<'EOF'
seed: 7
checkpoint_every: 1
arm: {velocity_limit: [1000, 1000, 1000], position_min: [-100, -100, -100], position_max: [100, 100, 100]}
task:
  action_scale: [0.2, 0.6, 0.12]
  observation: {error_scale: 0.01, rate_scale: 0.1, integral_scale: 0.01, desired: true}
pair1: &pair {hidden: [16, 16], gamma: 0.9, actor_lr: 1.0e-4, critic_lr: 1.0e-3, batch_size: 8, buffer_size: 1000, warmup_steps: 20}
pair2: *pair
stage1: {trajectory: circle2d, threshold: 0.00001, max_episodes: 2, points: 50}
stage2: {trajectory: helix3d, threshold: 0.00001, max_episodes: 2, points: 50}
EOF
procs_run "$work/local_train.log" "$bin/agent_service" train --config "$work/train.yaml" --in-process \
  --out "$work/local_train" || { fail "in-process training failed"; tail -n 20 "$work/local_train.log" >&2; }

# --- each loss ------------------------------------------------------------------
# start_twin ID DOMAIN [ARGS...]: twin_service in the twin's host (started with
# ip netns exec itself, which execs it, so $! is the service's own pid).
start_twin() {
  local id=$1 domain=$2
  shift 2
  ip netns exec "$(link_ns twin)" env ARMTWIN_TRANSPORT=udp "$bin/twin_service" --twin "$id" --domain "$domain" \
    "$@" >"$work/twin_${id}_$p.log" 2>&1 &
  procs_track $!
}

summary=()
for p in "${losses[@]}"; do
  link_loss "$p" || { fail "cannot set the loss to $p"; continue; }
  start_twin armR $replay_domain
  start_twin armT $train_domain --config "$work/train.yaml"

  t0=$(now)
  procs_run "$work/wait_armR_$p.log" link_exec agent "$bin/twinctl" wait --twin armR --domain $replay_domain \
    --timeout $timeout || { fail "P=$p: armR did not answer across the link"; cat "$work/wait_armR_$p.log" >&2; }
  procs_run "$work/wait_armT_$p.log" link_exec agent "$bin/twinctl" wait --twin armT --domain $train_domain \
    --timeout $timeout || { fail "P=$p: armT did not answer across the link"; cat "$work/wait_armT_$p.log" >&2; }
  t1=$(now)

  procs_run "$work/replay_$p.log" link_exec agent "$bin/twinctl" replay --twin armR --domain $replay_domain \
    --timeout $timeout --torques "$work/torques.csv" --out "$work/dds_$p.csv" "${initial[@]}" ||
    { fail "P=$p: the replay failed"; tail -n 5 "$work/replay_$p.log" >&2; }
  t2=$(now)
  cmp "$work/dds_$p.csv" "$work/sim.csv" || fail "P=$p: the replay over the lossy link differs from arm_sim's"

  procs_run "$work/train_$p.log" link_exec agent "$bin/agent_service" train --config "$work/train.yaml" --twin armT \
    --domain $train_domain --timeout $timeout --out "$work/train_$p" ||
    { fail "P=$p: the training failed"; tail -n 20 "$work/train_$p.log" >&2; }
  t3=$(now)
  for file in policy.ckpt checkpoint.ckpt stages.json; do
    cmp "$work/train_$p/$file" "$work/local_train/$file" ||
      fail "P=$p: $file trained over the lossy link differs from the in-process one"
  done
  cmp <(learning_columns "$work/train_$p/metrics.csv") <(learning_columns "$work/local_train/metrics.csv") ||
    fail "P=$p: metrics.csv over the lossy link differs from the in-process one"

  read -r received dropped < <(link_counts)
  [[ $p == 0 || $dropped -gt 0 ]] || fail "P=$p: the link dropped nothing ($received datagrams received)"
  summary+=("$(printf '| %s | %s | %s | %s | %s of %s |' "$p" "$(seconds "$t0" "$t1")" "$(seconds "$t1" "$t2")" \
    "$(seconds "$t2" "$t3")" "$dropped" "$received")")
  link_stop
done

echo "| loss P | twins answer (s) | replay of $replay_steps steps (s) | training (s) | datagrams dropped |"
echo "| --- | --- | --- | --- | --- |"
printf '%s\n' "${summary[@]}"

# --- cleanup leaves nothing -----------------------------------------------------
started=("${PROCS_PIDS[@]}")
cleanup
trap - EXIT
for pid in "${started[@]}"; do
  kill -0 "$pid" 2>/dev/null && fail "process $pid ($(tr '\0' ' ' </proc/"$pid"/cmdline 2>/dev/null)) left running"
done
left=$(link_left)
[[ -z "$left" ]] || fail "left behind: $left"

if [[ $failures -gt 0 ]]; then
  echo "loss_test: $failures failure(s)"
  exit 1
fi
echo "loss_test: ok"
