#!/usr/bin/env bash
# Integration test of scripts/run.sh, the main job, with real processes:
#   quick      `run.sh --quick` installs (a check), builds (up to date),
#              trains over DDS under disturbance_service's loads, runs the
#              suite and writes the report; every process it started is gone.
#              What the twin held is read from the statuses run.sh kept
#              (OUT/status/*.txt, twinctl wait's output), not from any log.
#              Its last lines are the goals (those of goals.json, which the
#              report's goals table shows too) and the stages that stopped
#              on their episode limit (train/stages.json).
#   require_goals  `run.sh --quick --require-goals`: a quick run misses
#              goals, so it exits 4, and still writes the report.
#   failure    a training config run.sh cannot use: non-zero exit, the
#              services it had started are stopped.
#   interrupt  SIGINT (Ctrl-C) during training: exit 130, everything stopped.
#   usage      bad options are refused before anything starts.
#   external   --external-services with no twin on the domain: a clear error
#              within --wait seconds, nothing started.
#   twins      `run.sh --quick --twins 3`: three twin services, the loads on
#              each when training starts, a training on all three at once
#              (metrics.csv's twin column), every twin's loads cancelled
#              before the suite, the suite spread over the three; with
#              --view, twin_view beside them, its address printed, and it
#              listing the three twins (its /api/twins) while they train.
# Usage: run_sh_test.sh BUILD_DIR CASE...   (each case on its own DDS domain)
set -uo pipefail

build_dir=$(cd "$1" && pwd); shift
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
work=$(mktemp -d "${TMPDIR:-/tmp}/run_sh_test.XXXXXX")
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }

# Every pid run.sh recorded is gone, and nothing is left on the domain.
expect_all_stopped() {
  local out=$1 domain=$2
  [[ -s "$out/pids" ]] || { fail "$out/pids: run.sh recorded no service"; return; }
  local pid
  for pid in $(cat "$out/pids"); do
    if kill -0 "$pid" 2>/dev/null; then
      fail "pid $pid ($(tr '\0' ' ' </proc/"$pid"/cmdline 2>/dev/null)) still running"
      kill -KILL "$pid" 2>/dev/null
    fi
  done
  local left
  left=$(pgrep -f -- "--domain $domain( |$)" || true)
  [[ -z "$left" ]] || { fail "processes left on domain $domain: $left"; pkill -KILL -f -- "--domain $domain( |$)"; }
}

# Field $2 of the twin status line in file $1 (its first; $3: of twin $3) (twinctl's: "status  arm0
# twin_service ok lockstep episode E step S commands A/R rejected resets A/R
# disturbances N active (A accepted, R rejected) missed M [last disturbance
# 'ID']"): active, accepted, rejected, last (the last disturbance id), mode.
status_field() {
  local line
  line=$(grep -m1 "^status  ${3:-}" "$1" 2>/dev/null) || return 0
  case "$2" in
    active) sed -n 's/.* disturbances \([0-9]*\) active .*/\1/p' <<<"$line" ;;
    accepted) sed -n 's/.* active (\([0-9]*\) accepted, .*/\1/p' <<<"$line" ;;
    rejected) sed -n 's/.* accepted, \([0-9]*\) rejected).*/\1/p' <<<"$line" ;;
    last) sed -n "s/.* last disturbance '\([^']*\)'.*/\1/p" <<<"$line" ;;
    mode) awk '{print $5}' <<<"$line" ;;
  esac
}

# The episodes in a metrics.csv (its rows but the header; 0 when absent).
episodes() { local n; n=$(wc -l <"$1" 2>/dev/null) || n=1; echo $(( n > 0 ? n - 1 : 0 )); }

# A valid PNG starts with its 8-byte signature.
is_png() { [[ "$(head -c 8 "$1" | od -An -tx1 | tr -d ' \n')" == "89504e470d0a1a0a" ]]; }

case_quick() {
  local out=$work/quick domain=111 log=$work/quick.log rc=0
  "$root/scripts/run.sh" --quick --build-dir "$build_dir" --domain $domain --out "$out" >"$log" 2>&1 || rc=$?
  [[ $rc -eq 0 ]] || { fail "run.sh --quick exited $rc"; tail -n 30 "$log" >&2; }
  grep -q "^run.sh: report: $out/suite/report.md$" "$log" || fail "run.sh did not print where the report is"
  local report=$out/suite/report.md
  [[ -s "$report" ]] || { fail "no $report"; return; }
  grep -q "QUICK RUN" "$report" || fail "the report does not say it is a quick run"
  local section
  for section in "## Results" "## Goals (the policy)" "## Figures"; do
    grep -qF "$section" "$report" || fail "report.md lacks '$section'"
  done
  # Every referenced figure exists and is a PNG; the training curves are among them.
  local figures
  figures=$(grep -o '](figures/[^)]*)' "$report" | sed 's/^](//; s/)$//')
  [[ -n "$figures" ]] || fail "report.md references no figure"
  local f
  for f in $figures; do
    is_png "$out/suite/$f" || fail "$f is not a PNG"
  done
  grep -q "training curves" "$report" || fail "report.md has no training curves"
  # Every table renders: a rule under each header, every row as wide as it.
  PYTHONPATH=$root/scripts /usr/bin/python3 -m armtwin_tools.tables check-tables "$report" >"$work/tables.log" 2>&1 ||
    { fail "report.md has a malformed table"; cat "$work/tables.log" >&2; }
  # Training ran over DDS, under the loads disturbance_service published
  # (the twin held them, and only them, when training started), and the
  # loads were cleared before the suite (the twin held none then, the
  # cancellation of every one, '*', its last accepted).
  [[ $(episodes "$out/train/metrics.csv") -ge 40 ]] || fail "train/metrics.csv has too few episodes"
  local s=$out/status/train.txt
  [[ "$(status_field "$s" mode)" == lockstep ]] || fail "no lockstep twin status when training started: $(cat "$s" 2>&1)"
  # scenarios/all_channels.yaml: tip_wrench and joint_load, both held
  # (run.sh waits for every one), in either order.
  [[ "$(status_field "$s" active)" == 2 && "$(status_field "$s" accepted)" == 2 ]] \
    || fail "the twin did not hold both loads when training started: $(cat "$s" 2>&1)"
  [[ "$(status_field "$s" last)" =~ ^(tip_wrench|joint_load)$ ]] \
    || fail "the twin's last disturbance is not one of all_channels.yaml's: $(cat "$s")"
  s=$out/status/suite.txt
  # (the training's own envelope draws, published with its resets, are
  # counted as accepted too: at least the scenario's two and the cancel).
  [[ "$(status_field "$s" active)" == 0 && "$(status_field "$s" accepted)" -ge 3 && "$(status_field "$s" rejected)" == 0 \
     && "$(status_field "$s" last)" == "*" ]] || fail "the loads were not cancelled before the suite: $(cat "$s" 2>&1)"
  grep -q '"environment": "DDS twin' "$out/suite/suite.json" || fail "the suite did not run over DDS"
  # Every result file the run wrote is what its schema says.
  /usr/bin/python3 "$root/tests/scripts/validate_results.py" "$root/docs/schema" "$out" >"$work/validate.log" 2>&1 \
    || { fail "result files do not match docs/schema"; head -n 20 "$work/validate.log" >&2; }
  expect_goals "$out" "$log"
  expect_all_stopped "$out" $domain
}

# The goals run.sh printed last, and the report's goals table, are those of
# OUT/suite/goals.json; the stages that stopped on their episode limit
# (OUT/train/stages.json) are said so; the error figures are in the report.
expect_goals() {
  local out=$1 log=$2 goals=$1/suite/goals.json
  [[ -s "$goals" ]] || { fail "no $goals"; return; }
  local id met line
  while read -r id met; do
    line=$(grep "^run.sh: goal $id: " "$log") || { fail "run.sh printed no line for goal $id"; continue; }
    if [[ $met == True ]]; then
      [[ "$line" == "run.sh: goal $id: met "* ]] || fail "goal $id is met in goals.json, run.sh says: $line"
    else
      [[ "$line" == "run.sh: goal $id: MISSED "* ]] || fail "goal $id is missed in goals.json, run.sh says: $line"
    fi
    grep -q "^| $id | .* | $([[ $met == True ]] && echo met || echo '\*\*MISSED\*\*') |$" "$out/suite/report.md" \
      || fail "the report's goals table has no row for $id as goals.json judges it"
  done < <(/usr/bin/python3 -c 'import json, sys
for g in json.load(open(sys.argv[1]))["goals"]: print(g["id"], g["met"])' "$goals")
  local n
  n=$(/usr/bin/python3 -c 'import json, sys; print(len(json.load(open(sys.argv[1]))["better_baselines"]))' "$goals")
  [[ $(grep -c "^run.sh: better: " "$log") -eq $n ]] || fail "run.sh did not print the $n better baseline(s)"
  # The goals come last, before "done": nothing but the stage lines between.
  local after
  after=$(sed -n '/^run.sh: goal /,$p' "$log" | grep -v '^run.sh: \(goal [^:]*\|goals\|better\|training\): ' | head -1)
  [[ "$after" == "run.sh: done in "* ]] || fail "something but the goals came before 'done': $after"
  # --quick cuts stage 2 to 2 episodes: it stops on its limit, and says so.
  grep -q '"ending": "episode limit"' "$out/train/stages.json" || fail "train/stages.json has no stage on its limit"
  grep -q "^run.sh: training: stage 2 stopped on its episode limit (2 episodes) without reaching its threshold" "$log" \
    || fail "run.sh did not say that stage 2 stopped on its episode limit"
  local c
  for c in impulse constant mismatch; do
    grep -qF "](figures/error_$c.png)" "$out/suite/report.md" || fail "the report has no error figure for $c"
  done
}

case_twins() {
  local out=$work/twins domain=110 log=$work/twins.log rc=0 twin s port listed=""
  port=$(/usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
  "$root/scripts/run.sh" --quick --twins 3 --view --view-port "$port" --no-install --no-build --build-dir "$build_dir" \
    --domain $domain --out "$out" >"$log" 2>&1 &
  local run=$!
  # While it runs, the view lists the three twins.
  for _ in $(seq 600); do
    listed=$(/usr/bin/python3 -c 'import json, sys, urllib.request
print(" ".join(t["id"] for t in json.load(urllib.request.urlopen(sys.argv[1], timeout=2))["twins"]))' \
      "http://127.0.0.1:$port/api/twins" 2>/dev/null) || listed=""
    [[ "$listed" == "arm0 arm1 arm2" ]] && break
    kill -0 $run 2>/dev/null || break
    sleep 0.2
  done
  [[ "$listed" == "arm0 arm1 arm2" ]] || fail "twin_view (--view) did not list the three twins: '$listed'"
  wait $run || rc=$?
  [[ $rc -eq 0 ]] || { fail "run.sh --quick --twins 3 exited $rc"; tail -n 30 "$log" >&2; }
  grep -q "^run.sh: view: http://127.0.0.1:$port/ " "$log" || fail "run.sh --view did not print the view's address"
  for twin in arm0 arm1 arm2; do
    s=$out/status/train.txt
    [[ "$(status_field "$s" active "$twin ")" == 2 && "$(status_field "$s" last "$twin ")" =~ ^(tip_wrench|joint_load)$ ]] \
      || fail "twin $twin did not hold the loads when training started: $(cat "$s" 2>&1)"
    s=$out/status/suite.txt
    [[ "$(status_field "$s" active "$twin ")" == 0 && "$(status_field "$s" last "$twin ")" == "*" ]] \
      || fail "twin $twin's loads were not cancelled before the suite: $(cat "$s" 2>&1)"
    grep -q "'$twin'" "$out/suite/suite.json" || fail "the suite did not run on $twin"
  done
  local twins
  twins=$(/usr/bin/python3 -c 'import csv, sys
print(" ".join(sorted({r["twin"] for r in csv.DictReader(open(sys.argv[1]))})))' "$out/train/metrics.csv")
  [[ "$twins" == "0 1 2" ]] || fail "metrics.csv's episodes are not from the three twins: '$twins'"
  [[ -s "$out/suite/goals.json" ]] || fail "no goals.json"
  expect_all_stopped "$out" $domain
}

case_require_goals() {
  local out=$work/require_goals domain=119 log=$work/require_goals.log rc=0
  "$root/scripts/run.sh" --quick --require-goals --no-install --no-build --build-dir "$build_dir" --domain $domain \
    --out "$out" >"$log" 2>&1 || rc=$?
  [[ $rc -eq 4 ]] || { fail "run.sh --quick --require-goals exited $rc, expected 4 (a quick run misses goals)"; tail -n 30 "$log" >&2; }
  [[ -s "$out/suite/report.md" ]] || fail "no report after missed goals"
  grep -q "^run.sh: report: $out/suite/report.md$" "$log" || fail "run.sh did not print where the report is"
  grep -q "^run.sh: a goal was missed (--require-goals): exit 4$" "$log" || fail "run.sh did not say a goal was missed"
  grep -q "MISSED" "$out/suite/report.md" || fail "the report does not show a missed goal"
  ! grep -q "run.sh: FAILED" "$log" || fail "missed goals were reported as a failure of the job"
  expect_goals "$out" "$log"
  expect_all_stopped "$out" $domain
}

case_failure() {
  local out=$work/failure domain=112 log=$work/failure.log rc=0
  printf 'stage1: {max_episodez: 3}\n' >"$work/bad.yaml"
  "$root/scripts/run.sh" --no-install --no-build --build-dir "$build_dir" --config "$work/bad.yaml" \
    --domain $domain --out "$out" >"$log" 2>&1 || rc=$?
  [[ $rc -ne 0 ]] || fail "run.sh with a bad config exited 0"
  grep -q "stage1.max_episodez" "$log" || fail "the error does not name the bad key"
  grep -q "run.sh: train failed" "$log" || fail "run.sh did not say which step failed"
  [[ ! -e "$out/suite" ]] || fail "the suite ran after training failed"
  expect_all_stopped "$out" $domain
}

case_interrupt() {
  local out=$work/interrupt domain=113 log=$work/interrupt.log rc=0
  # Job control, so that the background run.sh does not start with SIGINT
  # ignored (as a non-interactive shell's background jobs do).
  set -m
  "$root/scripts/run.sh" --no-install --no-build --build-dir "$build_dir" --domain $domain --out "$out" \
    >"$log" 2>&1 &
  local pid=$!
  set +m
  # Interrupt once training is under way: an episode is in its metrics.csv.
  local deadline=$(( $(date +%s) + 300 ))
  while [[ $(episodes "$out/train/metrics.csv") -lt 1 && $(date +%s) -lt $deadline ]] && kill -0 "$pid" 2>/dev/null; do
    sleep 0.1
  done
  [[ $(episodes "$out/train/metrics.csv") -ge 1 ]] || fail "training never started"
  kill -INT "$pid"
  wait "$pid" || rc=$?
  [[ $rc -eq 130 ]] || fail "run.sh exited $rc after SIGINT, expected 130"
  grep -q "run.sh: interrupted" "$log" || fail "run.sh did not say it was interrupted"
  [[ ! -e "$out/suite/suite.json" ]] || fail "the suite ran after the interrupt"
  expect_all_stopped "$out" $domain
}

case_usage() {
  local rc=0 log=$work/usage.log
  "$root/scripts/run.sh" --policy "$work/none.ckpt" --no-install --no-build --out "$work/usage" >"$log" 2>&1 || rc=$?
  [[ $rc -ne 0 ]] && grep -q "no file '$work/none.ckpt'" "$log" || fail "a missing --policy was not refused by name"
  rc=0
  "$root/scripts/run.sh" --domain 999 >"$log" 2>&1 || rc=$?
  [[ $rc -ne 0 ]] && grep -q "domain" "$log" || fail "--domain 999 was not refused"
  rc=0
  "$root/scripts/run.sh" --frobnicate >"$log" 2>&1 || rc=$?
  [[ $rc -ne 0 ]] && grep -q "unknown option '--frobnicate'" "$log" || fail "an unknown option was not refused"
}

case_external() {
  local out=$work/external domain=118 log=$work/external.log rc=0 t0
  t0=$(date +%s)
  "$root/scripts/run.sh" --no-install --no-build --build-dir "$build_dir" --external-services --wait 3 \
    --domain $domain --out "$out" >"$log" 2>&1 || rc=$?
  [[ $rc -ne 0 ]] || fail "run.sh --external-services with no twin exited 0"
  grep -q "no twin 'arm0' answered on domain $domain within 3 s" "$log" || { fail "no clear error for a missing twin"; tail -n 5 "$log" >&2; }
  [[ $(( $(date +%s) - t0 )) -lt 20 ]] || fail "run.sh took more than 20 s to give up with --wait 3"
  [[ ! -e "$out/pids" ]] || fail "run.sh started services with --external-services"
  [[ ! -e "$out/train" ]] || fail "training started without a twin"
  rc=0
  "$root/scripts/run.sh" --external-services --wait 0 --out "$work/ext0" >"$log" 2>&1 || rc=$?
  [[ $rc -ne 0 ]] && grep -q "\-\-wait must be" "$log" || fail "--wait 0 was not refused"
}

for c in "$@"; do
  echo "--- $c"
  "case_$c"
done
[[ $failures -eq 0 ]] || { echo "$failures failure(s)" >&2; exit 1; }
echo "all passed"
