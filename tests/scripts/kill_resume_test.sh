#!/usr/bin/env bash
# agent_service survives SIGKILL: a small in-process training (a checkpoint
# every episode, so that about half of its time is spent writing
# checkpoints) is killed with SIGKILL twenty times in a row, at moments drawn
# from a seeded generator (below, "When each kill lands"), and started again
# (--resume once a checkpoint exists). After each kill:
#   - every file in the run directory is one of the run's own files, or the
#     temporary of a write the kill cut short (NAME.tmp.PID.RANDOM, PID a killed
#     process): no other name;
#   - checkpoint.ckpt and policy.ckpt, when there, load (an evaluation of
#     each exits 0);
#   - metrics.csv starts with its header.
# Every start must still be running when it is killed: a resume that cannot
# load its checkpoint exits at once. At least ten of the starts must be
# resumes from a checkpoint, and at least two kills must cut a write short.
# The last resume then runs to the end and
#   - exits 0, leaving no temporary behind;
#   - its metrics.csv has each episode once, 1 to the budget, in order;
#   - its policy.ckpt, checkpoint.ckpt and stages.json are byte for byte,
#     and its metrics.csv but for the time columns, those of the same
#     training run uninterrupted.
# DDS domains 132 (the killed run) and 133 (the uninterrupted one): the
# metrics topic only, training is in-process.
# Usage: kill_resume_test.sh BUILD_DIR
set -uo pipefail

build_dir=$(cd "$1" && pwd)
agent=$build_dir/bin/agent_service
work=$(mktemp -d "${TMPDIR:-/tmp}/kill_resume_test.XXXXXX")
# shellcheck source-path=SCRIPTDIR source=../../scripts/lib/procs.sh
source "$(dirname "${BASH_SOURCE[0]}")/../../scripts/lib/procs.sh"
trap 'procs_cleanup 0 "$work"' EXIT  # no grace: what still runs is killed at once
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }

kills=20
RANDOM=20240917  # the delays, the same on every run
run=$work/run

# 1000 short episodes (50 points), small networks and buffers: an episode
# and its checkpoint take about 20 ms, half of it writing the checkpoint.
# The arm's limits are loose so that episodes run whole; the thresholds are
# out of reach, so both stages run to their episode limits.
cat >"$work/config.yaml" <<'EOF'
seed: 7
checkpoint_every: 1
task:
  action_scale: [0.2, 0.6, 0.12]
  observation: {error_scale: 0.01, rate_scale: 0.1, integral_scale: 0.01, integral_limit: 0.05, desired: true}
pair1: &pair {hidden: [16, 16], gamma: 0.9, actor_lr: 1.0e-4, critic_lr: 1.0e-3, batch_size: 16, buffer_size: 1000, warmup_steps: 50, noise: gaussian, noise_sigma: 0.05}
pair2: *pair
stage1: {trajectory: circle2d, threshold: 0.0001, max_episodes: 500, points: 50, evaluate_every: 100}
stage2: {trajectory: helix3d, threshold: 0.0001, max_episodes: 500, points: 50, evaluate_every: 100}
arm: {velocity_limit: [1000, 1000, 1000], position_min: [-100, -100, -100], position_max: [100, 100, 100]}
EOF
budget=1000
own_files=" config.yaml metrics.csv checkpoint.ckpt policy.ckpt best.ckpt best.json stages.json timing.json "

# The same training uninterrupted, alongside.
"$agent" train --config "$work/config.yaml" --in-process --domain 133 --out "$work/straight" \
  >"$work/straight.log" 2>&1 &
straight=$!
procs_track "$straight"

# `agent_service train` into $run: a resume when there is a checkpoint.
start() {
  if [[ -f "$run/checkpoint.ckpt" ]]; then
    "$agent" train --resume --in-process --domain 132 --out "$run" >"$1" 2>&1 &
  else
    "$agent" train --config "$work/config.yaml" --in-process --domain 132 --out "$run" >"$1" 2>&1 &
  fi
}

# The run directory after a kill: only its own files and the temporaries of
# killed writers; the checkpoint and the policy load.
check_after_kill() {
  local k=$1 path name base pid
  for path in "$run"/*; do
    [[ -e "$path" ]] || continue
    name=$(basename "$path")
    [[ "$own_files" == *" $name "* ]] && continue
    base=${name%.tmp.*}
    pid=${name##*.tmp.}
    pid=${pid%%.*}  # NAME.tmp.PID.RANDOM
    if [[ "$base" != "$name" && "$own_files" == *" $base "* && " ${killed[*]} " == *" $pid "* ]]; then
      continue
    fi
    fail "kill $k: '$name' in the run directory is neither a run file nor a killed writer's temporary"
  done
  for name in checkpoint.ckpt policy.ckpt; do
    [[ -f "$run/$name" ]] || continue
    if ! "$agent" evaluate --policy "$run/$name" --trajectory circle2d --in-process --domain 132 \
      --out "$work/eval" >"$work/eval.log" 2>&1; then
      fail "kill $k: $name does not load"
      tail -n 3 "$work/eval.log" >&2
    fi
  done
  if [[ -f "$run/metrics.csv" ]] && [[ "$(head -c 6 "$run/metrics.csv")" != "stage," ]]; then
    fail "kill $k: metrics.csv does not start with its header"
  fi
}

# The episode of metrics.csv's last row (0 when there is none).
last_episode() {
  local line
  line=$(tail -n 1 "$run/metrics.csv" 2>/dev/null)
  line=${line#*,}
  line=${line%%,*}
  [[ "$line" =~ ^[0-9]+$ ]] && echo "$line" || echo 0
}

# Waits until process $1 has trained $2 episodes past episode $3 (at most
# 60 s; not at all when it has ended).
await_episodes() {
  local pid=$1 target=$(($2 + $3)) until=$((SECONDS + 60))
  while kill -0 "$pid" 2>/dev/null && [[ $(last_episode) -lt $target && $SECONDS -lt $until ]]; do
    sleep 0.01
  done
}

# Waits until process $1 is writing a checkpoint: its temporary is there.
await_write() {
  local pid=$1 until=$((SECONDS + 60))
  while kill -0 "$pid" 2>/dev/null && [[ $SECONDS -lt $until ]]; do
    compgen -G "$run/checkpoint.ckpt.tmp.$pid.*" >/dev/null && return
    compgen -G "$run/policy.ckpt.tmp.$pid.*" >/dev/null && return
  done
}

# When each kill lands, from the seeded generator: most a random number of
# episodes (0 to 13; 0 for about a third: from the start, while it starts,
# loads its checkpoint and resumes) and a random 0-299 ms into the training;
# every fifth at its next checkpoint write, 1 to 10 episodes on. Counted in
# episodes rather than seconds, the kills cover the same share of the
# training on a fast machine and on a slow one.
killed=()
resumes=0
in_write=0
began=$SECONDS
for ((k = 1; k <= kills; k++)); do
  [[ -f "$run/checkpoint.ckpt" ]] && resumes=$((resumes + 1))
  from=$(last_episode)
  log=$work/start-$k.log
  start "$log"
  pid=$!
  procs_track "$pid"
  if ((k % 5 == 0)); then
    await_episodes "$pid" $((1 + RANDOM % 10)) "$from"
    await_write "$pid"
  else
    ahead=$((RANDOM % 20 - 6))
    delay_ms=$((RANDOM % 300))
    ((ahead > 0)) && await_episodes "$pid" "$ahead" "$from"
    sleep "0.$(printf '%03d' "$delay_ms")"
  fi
  if kill -KILL "$pid" 2>/dev/null; then
    wait "$pid" 2>/dev/null
    killed+=("$pid")
    compgen -G "$run/*.tmp.$pid.*" >/dev/null && in_write=$((in_write + 1))
  else
    wait "$pid"
    rc=$?
    fail "start $k exited $rc by itself before its kill (0: it finished the budget of $budget episodes)"
    tail -n 5 "$log" >&2
  fi
  check_after_kill "$k"
done
echo "$kills kills in $((SECONDS - began)) s, the last after episode $(last_episode) of $budget:" \
  "$resumes starts resumed a checkpoint, $in_write kills cut a write short"
[[ $resumes -ge 10 ]] || fail "only $resumes of $kills starts found a checkpoint to resume"
[[ $in_write -ge 2 ]] || fail "only $in_write kills landed during a write"

# The last resume runs to the end.
log=$work/last.log
start "$log"
pid=$!
procs_track "$pid"
wait "$pid"
rc=$?
[[ $rc -eq 0 ]] || { fail "the last resume exited $rc"; tail -n 5 "$log" >&2; }
for path in "$run"/*.tmp.*; do
  [[ -e "$path" ]] && fail "a temporary is left after the run: $(basename "$path")"
done
episodes=$(awk -F, 'NR > 1 { if ($2 != NR - 1) { bad = 1 } n++ } END { print (bad ? "out of order" : n) }' \
  "$run/metrics.csv")
[[ "$episodes" == "$budget" ]] ||
  fail "metrics.csv's episodes are not 1 to $budget, each once and in order: $episodes"

wait "$straight"
rc=$?
[[ $rc -eq 0 ]] || { fail "the uninterrupted run exited $rc"; tail -n 5 "$work/straight.log" >&2; }
for name in policy.ckpt checkpoint.ckpt stages.json; do
  cmp -s "$run/$name" "$work/straight/$name" || fail "$name differs from the uninterrupted run's"
done
without_times() { cut -d, -f1-10,13- "$1"; }
cmp -s <(without_times "$run/metrics.csv") <(without_times "$work/straight/metrics.csv") ||
  fail "metrics.csv (but for its time columns) differs from the uninterrupted run's"

[[ $failures -eq 0 ]] || { echo "$failures failure(s)" >&2; exit 1; }
echo "all passed"
