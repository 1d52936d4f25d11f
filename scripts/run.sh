#!/usr/bin/env bash
# The main job: train the controller over DDS, run the paper suite against
# the baselines, judge the policy's goals, write the report.
#
#   scripts/run.sh                      # install, build, train, evaluate, report
#   scripts/run.sh --quick              # a short training: a smoke run (the report says so)
#   scripts/run.sh --policy models/default.ckpt     # no training: the suite and the report
#   scripts/run.sh --require-goals      # exit 4 unless the policy meets every goal
#
# It starts twin_service, disturbance_service and agent_service as separate
# processes on one DDS domain:
#   1. twin_service (lockstep) is the arm;
#   2. disturbance_service publishes the training loads (--train-scenario)
#      to the twin, and agent_service trains sequentially (--config) once
#      the twin holds them (twinctl wait --disturbances 1); then the loads
#      are cancelled (twinctl cancel --all);
#   3. agent_service runs `evaluate --suite paper` against the same twin,
#      and `agent_service goals` judges the policy's goals (OUT/suite/goals.json);
#      then `evaluate --suite envelope`, the held-out loads of
#      scenarios/envelope.yaml, with the envelope's goals (OUT/envelope/envelope.json),
#      and `evaluate --suite late`, the tracking cases and the constant load
#      one control period late, with their goals (OUT/late/goals.json);
#   4. scripts/report.py writes OUT/suite/report.md and its figures.
# Its last lines: one per goal (met or MISSED, the figure against the goal),
# the baselines that beat the policy on a disturbed or drifted case, a line
# for each training stage that stopped on its episode limit without
# reaching its threshold (OUT/train/stages.json), then where the report is.
# Every process it started is stopped on exit, failure or Ctrl-C; it exits
# non-zero on any failure, and prints where the report is. Readiness is the
# twin's own status (twinctl wait), never a log line; the twin's status when
# it answered, when training started and when the suite started is kept in
# OUT/status/{ready,train,suite}.txt.
#
# With --external-services it starts no service: twin_service (and, unless
# --train-scenario none, a disturbance_service publishing that scenario) run
# elsewhere on --domain, e.g. each in its own container (docker/compose.yaml).
# It waits for the twin (and its loads), trains, clears the loads with
# twinctl cancel --all, and runs the suite against the same twin.
#
# Options:
#   --quick                 short training (stage 1 and 2 episode limits cut) and 2 envelope
#                           scenarios, marked in the report
#   --envelope-count N      scenarios of the envelope suite (default 64)
#   --require-goals         exit 4 when any goal is missed (after writing the report)
#   --policy FILE           skip training; evaluate this policy
#   --config FILE           training config (default configs/default.yaml)
#   --train-scenario FILE   disturbances to train under (default scenarios/all_channels.yaml;
#                           "none" trains without)
#   --seed N                training seed (default: the config's)
#   --set KEY=VALUE         a change to the training config (repeatable; agent_service train --set)
#   --domain N              DDS domain id (default 42, or $ARMTWIN_DOMAIN)
#   --out DIR               output directory (default runs/run-YYYYmmdd-HHMMSS)
#   --build-dir DIR         build directory (default build)
#   --no-install            do not run scripts/install-deps.sh (packages already there)
#   --no-build              do not configure and build (binaries already in BUILD/bin)
#   --external-services     use a twin (and loads) already on --domain; start none
#   --twins N               a fleet: N twins arm0 ... arm{N-1} (each its own twin_service, the loads
#                           published to each), trained on at once in lockstep (agent_service train
#                           --twins) and the suite spread over them (default 1: twin arm0 alone)
#   --wait S                seconds to wait for the twin (and its loads) to answer (default 60)
#   --view                  start twin_view beside the run and print its address: every twin of the
#                           run live in a browser (docs/twin_view.md); --view-port N (default 8080)
#   --security DIR          a secured domain (docs/security.md): every service joins with its role's
#                           files in DIR (scripts/make-pki.sh DIR makes them); default $ARMTWIN_SECURITY
#
# Exit codes: 0 done; 4 --require-goals and a goal missed (the report is
# written); 130 interrupted; 1 any other failure (the step and its log named).
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"

quick=0
envelope_count=
require_goals=0
policy=""
sets=()
config=configs/default.yaml
train_scenario=scenarios/all_channels.yaml
seed=""
domain=${ARMTWIN_DOMAIN:-42}
out=""
build_dir=build
install=1
build=1
external=0
wait_s=60
twin=arm0
twins_n=1
security=${ARMTWIN_SECURITY:-}
view=0
view_port=8080

die() { echo "run.sh: $*" >&2; exit 1; }
need_value() { [[ $# -ge 2 && -n "$2" ]] || die "$1 needs a value"; }
while [[ $# -gt 0 ]]; do
  case "$1" in
    --quick) quick=1 ;;
    --envelope-count) need_value "$@"; envelope_count=$2; shift ;;
    --require-goals) require_goals=1 ;;
    --policy) need_value "$@"; policy=$2; shift ;;
    --config) need_value "$@"; config=$2; shift ;;
    --train-scenario) need_value "$@"; train_scenario=$2; shift ;;
    --seed) need_value "$@"; seed=$2; shift ;;
    --set) need_value "$@"; sets+=("$2"); shift ;;
    --domain) need_value "$@"; domain=$2; shift ;;
    --out) need_value "$@"; out=$2; shift ;;
    --build-dir) need_value "$@"; build_dir=$2; shift ;;
    --no-install) install=0 ;;
    --no-build) build=0 ;;
    --external-services) external=1 ;;
    --wait) need_value "$@"; wait_s=$2; shift ;;
    --twins) need_value "$@"; twins_n=$2; shift ;;
    --security) need_value "$@"; security=$2; shift ;;
    --view) view=1 ;;
    --view-port) need_value "$@"; view_port=$2; shift ;;
    -h|--help) sed -n '2,/^set -euo pipefail$/p' "${BASH_SOURCE[0]}" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
  shift
done

[[ "$domain" =~ ^[0-9]+$ && "$domain" -le 232 ]] || die "--domain must be a DDS domain id 0-232, got '$domain'"
[[ "$view_port" =~ ^[0-9]+$ && "$view_port" -ge 1 && "$view_port" -le 65535 ]] ||
  die "--view-port must be a TCP port 1-65535, got '$view_port'"
[[ -z "$seed" || "$seed" =~ ^[0-9]+$ ]] || die "--seed must be a non-negative integer, got '$seed'"
[[ "$wait_s" =~ ^[0-9]+$ && "$wait_s" -ge 1 ]] || die "--wait must be a whole number of seconds >= 1, got '$wait_s'"
[[ "$twins_n" =~ ^[0-9]+$ && "$twins_n" -ge 1 && "$twins_n" -le 256 ]] ||
  die "--twins must be a number of twins 1-256, got '$twins_n'"
# The fleet's ids, and the same joined by commas for the agent's --twins.
fleet=()
for ((k = 0; k < twins_n; k++)); do fleet+=("arm$k"); done
fleet_csv=$(IFS=,; echo "${fleet[*]}")
if [[ -n "$security" ]]; then
  [[ -f "$security/ca.pem" ]] || die "--security: '$security' holds no ca.pem (make it with scripts/make-pki.sh DIR)"
  security=$(cd "$security" && pwd)
  # Every service this script starts reads it, each as its own role.
  export ARMTWIN_SECURITY="$security"
fi
if [[ -n "$policy" ]]; then
  [[ -f "$policy" ]] || die "--policy: no file '$policy'"
  [[ $quick -eq 0 ]] || die "--quick shortens training; with --policy there is none"
  [[ ${#sets[@]} -eq 0 ]] || die "--set changes the training config; with --policy there is none"
else
  [[ -f "$config" ]] || die "--config: no file '$config'"
fi
[[ "$train_scenario" == none || -f "$train_scenario" ]] || die "--train-scenario: no file '$train_scenario'"
[[ -n "$out" ]] || out=runs/run-$(date +%Y%m%d-%H%M%S)
[[ ! -e "$out/suite/suite.json" ]] || die "--out: '$out' already holds a run; choose another directory"
mkdir -p "$out/logs"
out=$(cd "$out" && pwd)
logs=$out/logs
bin=$build_dir/bin

# --- processes: every one started is stopped, whatever happens ----------
# shellcheck source-path=SCRIPTDIR source=lib/procs.sh
source "$root/scripts/lib/procs.sh"
pids=()      # long-running services
child=""     # the foreground step, run in the background so a signal interrupts the wait
goals_missed=0  # --require-goals and a goal missed: exit 4, not a failure of the job
# Stops processes: SIGTERM, SIGKILL to any still running 5 s later.
stop_pid() { procs_stop 5 "$@"; }
cleanup() {
  local rc=$?
  trap - EXIT INT TERM
  stop_pid "$child" "${pids[@]}"
  wait 2>/dev/null || true
  if [[ $rc -ne 0 && ! ( $rc -eq 4 && $goals_missed -eq 1 ) ]]; then
    echo "run.sh: FAILED (exit $rc); logs in $logs" >&2
  fi
  exit "$rc"
}
trap cleanup EXIT
trap 'echo "run.sh: interrupted" >&2; exit 130' INT TERM

# Runs a step in the foreground (its output to the terminal and its log).
step() {
  local name=$1; shift
  echo "run.sh: $name: $*"
  "$@" > >(tee -a "$logs/$name.log") 2>&1 &
  child=$!
  local rc=0
  wait "$child" || rc=$?
  child=""
  [[ $rc -eq 0 ]] || die "$name failed (exit $rc); see $logs/$name.log"
}

# Starts a long-running service in the background, logging to its file.
service() {
  local name=$1; shift
  echo "run.sh: starting $name: $*"
  "$@" >"$logs/$name.log" 2>&1 &
  pids+=($!)
  echo "$!" >>"$out/pids"
}

# Waits (twinctl wait, up to --wait seconds) until the twin answers holding
# at least $2 disturbances, and keeps its status in OUT/status/$1.txt. $3:
# the name of the service we started that this waits on (its pid the last
# in pids), which must not exit meanwhile; "" for services run elsewhere.
await_twin() {
  local moment=$1 min_active=$2 service=$3 pid="" rc=0 one
  [[ -z "$service" ]] || pid=${pids[-1]}
  mkdir -p "$out/status"
  : >"$out/status/$moment.txt"
  for one in "${fleet[@]}"; do
    echo "run.sh: waiting up to $wait_s s for twin '$one' on domain $domain with >= $min_active disturbance(s)"
    "$bin/twinctl" wait --twin "$one" --domain "$domain" --disturbances "$min_active" --timeout "$wait_s" \
      >>"$out/status/$moment.txt" 2> >(tee -a "$logs/wait.log" >&2) &
    child=$!
    while kill -0 "$child" 2>/dev/null; do
      if [[ -n "$pid" ]] && ! kill -0 "$pid" 2>/dev/null; then
        stop_pid "$child"
        die "$service exited early; see $logs/$service.log"
      fi
      sleep 0.1
    done
    rc=0
    wait "$child" || rc=$?
    child=""
    local hint="is twin_service running there?"
    [[ -z "$service" ]] || hint="see $logs/$service.log"
    case $rc in
      0) echo "run.sh: twin: $(tail -n 1 "$out/status/$moment.txt")" ;;
      2) [[ -n "$service" ]] || hint="--external-services: $hint"
         die "no twin '$one' answered on domain $domain within $wait_s s ($hint)" ;;
      3) [[ -n "$service" ]] || hint="is disturbance_service publishing $train_scenario on domain $domain?"
         die "twin '$one' holds fewer than $min_active disturbance(s) after $wait_s s ($hint)" ;;
      *) die "twinctl wait failed (exit $rc); see $logs/wait.log" ;;
    esac
  done
}

start=$(date +%s)
# --- 1. install and build -------------------------------------------------
if [[ $install -eq 1 ]]; then step install scripts/install-deps.sh; fi
if [[ $build -eq 1 ]]; then
  step configure cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release
  view_target=()
  [[ $view -eq 0 ]] || view_target=(twin_view)
  step build cmake --build "$build_dir" -j"${JOBS:-2}" --target twin_service disturbance_service agent_service twinctl \
    ${view_target[@]+"${view_target[@]}"}
fi
exes=(twin_service disturbance_service agent_service twinctl)
[[ $view -eq 0 ]] || exes+=(twin_view)
for exe in "${exes[@]}"; do
  [[ -x "$bin/$exe" ]] || die "no $bin/$exe: build first (or drop --no-build)"
done
built=$(date +%s)

# --- 2. the twin -----------------------------------------------------------
if [[ $external -eq 1 ]]; then
  # Services started elsewhere: the twin, and its loads unless none are to come.
  loads=1
  [[ "$train_scenario" != none ]] || loads=0
  await_twin ready $loads ""
else
  for one in "${fleet[@]}"; do
    name=twin_service
    [[ $twins_n -eq 1 ]] || name=twin_service_$one
    service "$name" "$bin/twin_service" --twin "$one" --domain "$domain" --mode lockstep
  done
  await_twin ready 0 "$name"
fi

# --- the view, beside the run ----------------------------------------------
if [[ $view -eq 1 ]]; then
  service twin_view "$bin/twin_view" --domain "$domain" --port "$view_port"
  # Its address once it serves (it exits at once if the port is taken).
  for _ in $(seq 100); do
    (exec 3<>"/dev/tcp/127.0.0.1/$view_port") 2>/dev/null && break
    kill -0 "${pids[-1]}" 2>/dev/null || die "twin_view did not start; see $logs/twin_view.log"
    sleep 0.1
  done
  echo "run.sh: view: http://127.0.0.1:$view_port/ (every twin of domain $domain, live; docs/twin_view.md)"
fi

# --- 3. training over DDS, under disturbance_service's loads ---------------
train_dir=$out/train
if [[ -z "$policy" ]]; then
  train_args=(train --config "$config" --domain "$domain" --out "$train_dir")
  if [[ $twins_n -eq 1 ]]; then train_args+=(--twin "$twin"); else train_args+=(--twins "$fleet_csv"); fi
  [[ -z "$seed" ]] || train_args+=(--seed "$seed")
  for kv in ${sets[@]+"${sets[@]}"}; do train_args+=(--set "$kv"); done
  if [[ $quick -eq 1 ]]; then
    # A smoke run: the whole pipeline, not a trained policy.
    # One check per round rather than one per delay (the default checks on
    # time, half and a whole period late).
    train_args+=(--set stage1.max_episodes=40 --set stage2.max_episodes=2 --set stage2.evaluate_every=1
                 --set "stage1.check_command_delays=[]" --set "stage2.check_command_delays=[]")
  fi
  if [[ "$train_scenario" != none ]]; then
    # Every one of the scenario's loads, before the first reset: a training
    # that began with only some of them would not be the in-process one.
    train_loads=$("$bin/disturbance_service" --scenario "$train_scenario" --check) \
      || die "--train-scenario: $train_scenario is not a scenario disturbance_service can publish"
    if [[ $external -eq 0 ]]; then
      service disturbance_service "$bin/disturbance_service" --scenario "$train_scenario" --twins "$fleet_csv" \
        --domain "$domain"
      await_twin train "$train_loads" disturbance_service
    else
      await_twin train "$train_loads" ""
    fi
    train_args+=(--wait-disturbances "$train_loads")
  else
    await_twin train 0 ""
  fi
  step train "$bin/agent_service" "${train_args[@]}"
  # The policy of the best check of stage 2 (the same as the final one when
  # the stage reached its threshold); the final one if no check ran.
  policy=$train_dir/policy.ckpt
  [[ ! -f "$train_dir/best.ckpt" ]] || policy=$train_dir/best.ckpt
fi
if [[ "$train_scenario" != none && ( -d "$train_dir" || $external -eq 1 ) ]]; then
  # The suite sets its own disturbances: stop the service (ours), clear the twin.
  [[ $external -eq 1 ]] || stop_pid "${pids[-1]}"
  for one in "${fleet[@]}"; do step cancel "$bin/twinctl" cancel --twin "$one" --all --domain "$domain" --role injector; done
fi
trained=$(date +%s)
await_twin suite 0 ""

# --- 4. the suite, over DDS ------------------------------------------------
step suite "$bin/agent_service" evaluate --suite paper --policy "$policy" --twins "$fleet_csv" --domain "$domain" \
  --out "$out/suite"
evaluated=$(date +%s)
# The held-out loads of the envelope (docs/envelope.md), on the same twins.
[[ -n "$envelope_count" ]] || { envelope_count=64; [[ $quick -eq 0 ]] || envelope_count=2; }
step envelope "$bin/agent_service" evaluate --suite envelope --count "$envelope_count" --policy "$policy" \
  --twins "$fleet_csv" --domain "$domain" --out "$out/envelope"
enveloped=$(date +%s)
# The tracking cases and the constant load, each command one period late.
step late "$bin/agent_service" evaluate --suite late --policy "$policy" --twins "$fleet_csv" --domain "$domain" \
  --out "$out/late"
lated=$(date +%s)
# The policy's goals, judged from suite.json (goals.json beside it), then
# the envelope's (envelope.json): exit 4 is a goal missed, anything else
# but 0 a failure.
goals_rc=0
"$bin/agent_service" goals "$out/suite" --require >"$logs/goals.log" 2>&1 || goals_rc=$?
[[ $goals_rc -eq 0 || $goals_rc -eq 4 ]] || die "goals failed (exit $goals_rc); see $logs/goals.log"
# The envelope's goal lines are those agent_service printed (GoalLines);
# whether all were met is envelope.json's all_met.
grep -E '^(goal |goals: )' "$logs/envelope.log" >"$logs/envelope_goals.log" || true
envelope_rc=0
/usr/bin/python3 -c 'import json, sys; sys.exit(0 if json.load(open(sys.argv[1]))["all_met"] else 4)' \
  "$out/envelope/envelope.json" 2>>"$logs/envelope_goals.log" || envelope_rc=$?
[[ $envelope_rc -eq 0 || $envelope_rc -eq 4 ]] || die "the envelope's goals failed (exit $envelope_rc); see $logs/envelope_goals.log"
[[ $envelope_rc -eq 0 ]] || goals_rc=4
late_rc=0
"$bin/agent_service" goals "$out/late" --require >"$logs/late_goals.log" 2>&1 || late_rc=$?
[[ $late_rc -eq 0 || $late_rc -eq 4 ]] || die "the late goals failed (exit $late_rc); see $logs/late_goals.log"
[[ $late_rc -eq 0 ]] || goals_rc=4

# --- 5. the report -------------------------------------------------------
report_args=("$out/suite" --envelope "$out/envelope" --late "$out/late")
where="on domain $domain"
[[ $twins_n -eq 1 ]] || where="on domain $domain, $twins_n twins ($fleet_csv)"
note="run.sh $where: build $((built - start)) s"
[[ $external -eq 0 ]] || note="run.sh $where, services started elsewhere (--external-services, DDS transport ${ARMTWIN_TRANSPORT:-default}): build $((built - start)) s"
if [[ -d "$train_dir" ]]; then
  report_args+=(--training "$train_dir")
  note+=", training $((trained - built)) s over DDS"
  [[ "$train_scenario" == none ]] || note+=" under $train_scenario (disturbance_service)"
else
  note+=", no training (--policy $policy)"
fi
note+=", suite $((evaluated - trained)) s, envelope ($envelope_count scenarios) $((enveloped - evaluated)) s"
note+=", late suite $((lated - enveloped)) s"
[[ $quick -eq 0 ]] || note="QUICK RUN (--quick: training cut to 40 + 2 episodes, 2 envelope scenarios; the policy is not trained, its figures mean nothing). $note"
step report /usr/bin/python3 scripts/report.py "${report_args[@]}" --note "$note"

# --- 6. the goals, and how training ended, last ---------------------------
sed 's/^/run.sh: /' "$logs/goals.log"
sed 's/^/run.sh: /' "$logs/envelope_goals.log"
grep -E '^(goal |goals: )' "$logs/late_goals.log" | sed 's/^/run.sh: /' || true
if [[ -f "$train_dir/stages.json" ]]; then
  /usr/bin/python3 - "$train_dir/stages.json" <<'EOF'
import json
import sys

for s in json.load(open(sys.argv[1]))["stages"]:
    if s["ending"] == "episode limit":
        print(f"run.sh: training: stage {s['stage']} stopped on its episode limit ({s['max_episodes']} episodes) "
              f"without reaching its threshold ({s['threshold_m'] * 1e3:g} mm)")
EOF
fi
echo "run.sh: done in $(( $(date +%s) - start )) s"
echo "run.sh: report: $out/suite/report.md"
if [[ $require_goals -eq 1 && $goals_rc -eq 4 ]]; then
  goals_missed=1
  echo "run.sh: a goal was missed (--require-goals): exit 4" >&2
  exit 4
fi
