#!/usr/bin/env bash
# A seed sweep: trains one config with each seed, runs the paper suite on
# each seed's policy, and writes one table of the goals across the seeds.
#
#   scripts/seed-sweep.sh configs/default.yaml 1 2 3 4 5 --jobs 2
#   scripts/seed-sweep.sh configs/robust.yaml 1 2 3 --jobs 2 --out runs/sweep-robust
#   scripts/seed-sweep.sh configs/tuned.yaml 1 2 3 --scenario none --dds
#
# For each seed S, into OUT/seed-S/:
#   in-process (the default): `agent_service train --config CONFIG --seed S
#     --scenario FILE --in-process --out OUT/seed-S/train`, then `agent_service
#     evaluate --suite paper --policy P --in-process --out OUT/seed-S/suite`,
#     P the run's best.ckpt if it has one, else its policy.ckpt, and the
#     envelope and late suites the same way into OUT/seed-S/envelope and
#     OUT/seed-S/late (as run.sh does); the output of all in OUT/seed-S/log.txt;
#   --dds: `scripts/run.sh --no-install --no-build --config CONFIG --seed S
#     --train-scenario FILE --out OUT/seed-S --domain D`: twin_service,
#     disturbance_service and agent_service as processes on DDS domain D
#     (one domain per seed), the report too; run.sh's output in
#     OUT/seed-S/log.txt, its logs in OUT/seed-S/logs/.
# Then `agent_service sweep OUT/seed-*/suite --out OUT` writes OUT/sweep.json
# and OUT/sweep.md (agent/experiments/sweep.h): per goal each seed's figure, the median,
# the worst and how many seeds meet it; how many meet every goal; each seed's
# training wall time, env steps (training episodes and checks, from its
# metrics.csv) and how each stage ended (its stages.json); and the median
# seed. sweep.md is printed at the end.
#
# Options (anywhere after CONFIG):
#   --out DIR          output directory (default runs/sweep-CONFIG-YYYYmmdd-HHMMSS, CONFIG's base name)
#   --scenario FILE    disturbances to train under (default scenarios/all_channels.yaml; "none": calm)
#   --dds              train and evaluate over DDS, through scripts/run.sh
#   --set KEY=VALUE    a change to the config for training (repeatable; agent_service train --set)
#   --jobs N           seeds trained and evaluated at once (default 1)
#   --domain N         DDS domain id of the first seed; the i-th seed (from 0) uses N + i (default 200).
#                      In-process runs use it too (agent_service publishes training metrics on it)
#   --build-dir DIR    where the built executables are (default build; BUILD/bin)
#   --envelope-count N scenarios of each seed's envelope suite (default 64, at its held-out seed)
#
# It exits non-zero, naming the seed and its log, if any seed fails (the
# table is still written from the others); on Ctrl-C it stops every seed.
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"

die() { echo "seed-sweep.sh: $*" >&2; exit 1; }
need_value() { [[ $# -ge 2 && -n "$2" ]] || die "$1 needs a value"; }

config=""
seeds=()
out=""
scenario=scenarios/all_channels.yaml
dds=0
sets=()
jobs=1
domain=200
build_dir=build
envelope_count=64
while [[ $# -gt 0 ]]; do
  case "$1" in
    --out) need_value "$@"; out=$2; shift ;;
    --scenario) need_value "$@"; scenario=$2; shift ;;
    --dds) dds=1 ;;
    --set) need_value "$@"; sets+=("$2"); shift ;;
    --jobs) need_value "$@"; jobs=$2; shift ;;
    --domain) need_value "$@"; domain=$2; shift ;;
    --build-dir) need_value "$@"; build_dir=$2; shift ;;
    --envelope-count) need_value "$@"; envelope_count=$2; shift ;;
    -h|--help) sed -n '2,/^set -euo pipefail$/p' "${BASH_SOURCE[0]}" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    -*) die "unknown option '$1' (see --help)" ;;
    *) if [[ -z "$config" ]]; then config=$1; else seeds+=("$1"); fi ;;
  esac
  shift
done

[[ -n "$config" ]] || die "usage: seed-sweep.sh CONFIG SEED... [options] (see --help)"
[[ -f "$config" ]] || die "no config file '$config'"
[[ ${#seeds[@]} -ge 1 ]] || die "give at least one seed after the config"
declare -A seen=()
for s in "${seeds[@]}"; do
  [[ "$s" =~ ^[0-9]+$ ]] || die "a seed must be a non-negative integer, got '$s'"
  [[ -z "${seen[$s]:-}" ]] || die "seed $s is given twice"
  seen[$s]=1
done
[[ "$scenario" == none || -f "$scenario" ]] || die "--scenario: no file '$scenario'"
[[ "$jobs" =~ ^[0-9]+$ && "$jobs" -ge 1 ]] || die "--jobs must be a whole number >= 1, got '$jobs'"
[[ "$domain" =~ ^[0-9]+$ ]] || die "--domain must be a DDS domain id, got '$domain'"
[[ "$envelope_count" =~ ^[0-9]+$ && "$envelope_count" -ge 1 ]] \
  || die "--envelope-count must be a whole number >= 1, got '$envelope_count'"
(( domain + ${#seeds[@]} - 1 <= 232 )) || die "--domain $domain + ${#seeds[@]} seeds goes past DDS domain id 232"
bin=$build_dir/bin
needed=(agent_service)
[[ $dds -eq 0 ]] || needed+=(twin_service disturbance_service twinctl)
for exe in "${needed[@]}"; do
  [[ -x "$bin/$exe" ]] || die "no $bin/$exe: build first (cmake --build $build_dir -j2 --target ${needed[*]})"
done
[[ -n "$out" ]] || out=runs/sweep-$(basename "${config%.*}")-$(date +%Y%m%d-%H%M%S)
for s in "${seeds[@]}"; do
  [[ ! -e "$out/seed-$s/suite/suite.json" ]] || die "--out: '$out/seed-$s' already holds a run; choose another directory"
done
mkdir -p "$out"
out=$(cd "$out" && pwd)

# --- one seed ------------------------------------------------------------
# The policy a training run gives: its best check's, else its last.
policy_of() { if [[ -f "$1/best.ckpt" ]]; then echo "$1/best.ckpt"; else echo "$1/policy.ckpt"; fi; }

# Trains seed $1 and runs its suite, in-process, on DDS domain $2 (for the metrics topic).
seed_in_process() {
  local seed=$1 dom=$2 dir=$out/seed-$1 t0 t1 t2
  local train_args=(train --config "$config" --seed "$seed" --in-process --domain "$dom" --out "$dir/train")
  [[ "$scenario" == none ]] || train_args+=(--scenario "$scenario")
  local kv
  for kv in ${sets[@]+"${sets[@]}"}; do train_args+=(--set "$kv"); done
  t0=$(date +%s)
  "$bin/agent_service" "${train_args[@]}" || return $?
  t1=$(date +%s)
  local policy
  policy=$(policy_of "$dir/train")
  "$bin/agent_service" evaluate --suite paper --policy "$policy" --in-process --domain "$dom" \
    --out "$dir/suite" || return $?
  # The envelope (at its held-out defaults) and late suites beside it, as
  # run.sh runs them: agent_service sweep judges their goals too.
  "$bin/agent_service" evaluate --suite envelope --count "$envelope_count" --policy "$policy" --in-process \
    --domain "$dom" --out "$dir/envelope" || return $?
  "$bin/agent_service" evaluate --suite late --policy "$policy" --in-process --domain "$dom" \
    --out "$dir/late" || return $?
  t2=$(date +%s)
  echo "seed-sweep.sh: seed $seed: training $((t1 - t0)) s, the paper, envelope and late suites $((t2 - t1)) s"
}

# The same through run.sh, over DDS on domain $2.
seed_dds() {
  local seed=$1 dom=$2 dir=$out/seed-$1 t0
  local args=(--no-install --no-build --build-dir "$build_dir" --config "$config" --seed "$seed"
              --train-scenario "$scenario" --out "$dir" --domain "$dom" --envelope-count "$envelope_count")
  local kv
  for kv in ${sets[@]+"${sets[@]}"}; do args+=(--set "$kv"); done
  t0=$(date +%s)
  "$root/scripts/run.sh" "${args[@]}" || return $?
  echo "seed-sweep.sh: seed $seed: run.sh (training, suite, report) $(( $(date +%s) - t0 )) s"
}

# Runs seed $1 (the $2-th) with its output in OUT/seed-S/log.txt; its exit code in OUT/seed-S/rc.
run_seed() {
  local seed=$1 dir=$out/seed-$1 rc=0
  mkdir -p "$dir"
  if [[ $dds -eq 1 ]]; then
    seed_dds "$seed" $((domain + $2)) >"$dir/log.txt" 2>&1 || rc=$?
  else
    seed_in_process "$seed" $((domain + $2)) >"$dir/log.txt" 2>&1 || rc=$?
  fi
  echo "$rc" >"$dir/rc"
  return "$rc"
}

# --- every seed, --jobs at a time -------------------------------------------
running=()  # pids of the seeds under way, each the leader of its own process group
stop_all() {
  local pid
  for pid in ${running[@]+"${running[@]}"}; do kill -TERM -- "-$pid" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap 'echo "seed-sweep.sh: interrupted; stopping every seed" >&2; stop_all; exit 130' INT TERM

# Forgets the seeds whose process has ended.
reap() {
  local still=() pid
  for pid in ${running[@]+"${running[@]}"}; do
    if kill -0 "$pid" 2>/dev/null; then still+=("$pid"); else wait "$pid" 2>/dev/null || true; fi
  done
  running=(${still[@]+"${still[@]}"})
}

start=$(date +%s)
mode="in-process"
[[ $dds -eq 0 ]] || mode="over DDS (scripts/run.sh), domains $domain-$((domain + ${#seeds[@]} - 1))"
echo "seed-sweep.sh: $config, seeds ${seeds[*]}, $mode, $jobs at a time, into $out"
set -m  # each seed in its own process group, so that stopping one stops what it started
for i in "${!seeds[@]}"; do
  while [[ ${#running[@]} -ge $jobs ]]; do sleep 0.5; reap; done
  echo "seed-sweep.sh: seed ${seeds[$i]}: started (log: $out/seed-${seeds[$i]}/log.txt)"
  run_seed "${seeds[$i]}" "$i" &
  running+=($!)
done
while [[ ${#running[@]} -gt 0 ]]; do sleep 0.5; reap; done
set +m

suites=()
failed=()
for s in "${seeds[@]}"; do
  rc=$(cat "$out/seed-$s/rc" 2>/dev/null || echo "?")
  if [[ "$rc" == 0 && -f "$out/seed-$s/suite/suite.json" ]]; then
    grep -h '^seed-sweep.sh: ' "$out/seed-$s/log.txt" || true
    suites+=("$out/seed-$s/suite")
  else
    failed+=("$s")
    echo "seed-sweep.sh: seed $s FAILED (exit $rc); see $out/seed-$s/log.txt" >&2
  fi
done
[[ ${#suites[@]} -gt 0 ]] || die "every seed failed"

# --- the table ---------------------------------------------------------------
"$bin/agent_service" sweep "${suites[@]}" --out "$out" >"$out/sweep.log" 2>&1 \
  || die "agent_service sweep failed; see $out/sweep.log"
cat "$out/sweep.md"
echo
echo "seed-sweep.sh: ${#suites[@]} seed(s) in $(( $(date +%s) - start )) s; table: $out/sweep.md ($out/sweep.json)"
[[ ${#failed[@]} -eq 0 ]] || die "seed(s) ${failed[*]} failed; the table holds the others"
