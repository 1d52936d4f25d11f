#!/usr/bin/env bash
# Integration test of scripts/seed-sweep.sh: a real sweep of two seeds on a
# tiny budget (configs/smoke.yaml), in-process, two at a time, on DDS domains
# 125-126 (agent_service's metrics topic). Learning is not judged, only the
# table:
#   - sweep.json holds both seeds, named by their training runs' seeds;
#   - each seed's figures are its own suite.json's (and goals.json's);
#   - each goal's median, worst and count agree with the per-seed numbers,
#     and the seeds meeting every goal and the median seed with the rule;
#   - each seed's env steps are its metrics.csv's, its stage endings its
#     stages.json's;
#   - sweep.md is printed at the end;
#   - bad arguments are refused before anything starts.
# Usage: seed_sweep_test.sh BUILD_DIR
set -uo pipefail

build_dir=$(cd "$1" && pwd)
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
work=$(mktemp -d "${TMPDIR:-/tmp}/seed_sweep_test.XXXXXX")
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }

# --- bad arguments ---------------------------------------------------------
rc=0
"$root/scripts/seed-sweep.sh" "$work/none.yaml" 1 --build-dir "$build_dir" >"$work/usage.log" 2>&1 || rc=$?
[[ $rc -ne 0 ]] && grep -q "no config file '$work/none.yaml'" "$work/usage.log" || fail "a missing config was not refused"
rc=0
"$root/scripts/seed-sweep.sh" "$root/configs/smoke.yaml" 1 x --build-dir "$build_dir" >"$work/usage.log" 2>&1 || rc=$?
[[ $rc -ne 0 ]] && grep -q "non-negative integer, got 'x'" "$work/usage.log" || fail "a bad seed was not refused"
rc=0
"$root/scripts/seed-sweep.sh" "$root/configs/smoke.yaml" 1 1 --build-dir "$build_dir" >"$work/usage.log" 2>&1 || rc=$?
[[ $rc -ne 0 ]] && grep -q "seed 1 is given twice" "$work/usage.log" || fail "a repeated seed was not refused"

# --- a real sweep of two seeds ----------------------------------------------
out=$work/sweep
log=$work/sweep.log
rc=0
"$root/scripts/seed-sweep.sh" "$root/configs/smoke.yaml" 5 6 --jobs 2 --domain 125 --build-dir "$build_dir" \
  --set stage2.points=400 --envelope-count 1 --out "$out" >"$log" 2>&1 || rc=$?
[[ $rc -eq 0 ]] || { fail "seed-sweep.sh exited $rc"; tail -n 40 "$log" >&2; }
grep -q "^# Seed sweep: 2 seeds$" "$log" || fail "sweep.md was not printed"
grep -q "^seed-sweep.sh: 2 seed(s) in .* s; table: $out/sweep.md" "$log" || fail "no closing line naming the table"
for s in 5 6; do
  [[ -s "$out/seed-$s/suite/goals.json" ]] || fail "seed $s: no suite/goals.json"
  [[ -s "$out/seed-$s/late/goals.json" ]] || fail "seed $s: no late/goals.json (the late suite)"
  grep -q '"scenarios": 1,' "$out/seed-$s/envelope/envelope.json" || fail "seed $s: no envelope suite of 1 scenario"
  [[ -s "$out/seed-$s/train/stages.json" ]] || fail "seed $s: no train/stages.json"
  grep -q "points: 400" "$out/seed-$s/train/config.yaml" || fail "seed $s: --set did not reach training"
  grep -q "^seed: $s$" "$out/seed-$s/train/config.yaml" || fail "seed $s: trained with another seed"
done

# The table against the seeds' own files.
/usr/bin/python3 - "$out" >"$work/check.log" 2>&1 <<'EOF' || { fail "sweep.json disagrees with the seeds' files"; cat "$work/check.log" >&2; }
import csv
import json
import sys
from pathlib import Path

out = Path(sys.argv[1])
sweep = json.load(open(out / "sweep.json"))
errors = []


def check(ok, what):
    if not ok:
        errors.append(what)


names = [s["name"] for s in sweep["seeds"]]
check(names == ["seed 5", "seed 6"], f"seeds {names}")
check([s["seed"] for s in sweep["seeds"]] == [5, 6], "seed numbers")
# Each seed's goals: the paper suite's, then the envelope's, then the late suite's.
def seed_goals(seed):
    paper = json.load(open(out / f"seed-{seed}/suite/goals.json"))["goals"]
    envelope = json.load(open(out / f"seed-{seed}/envelope/envelope.json"))["goals"]
    late = json.load(open(out / f"seed-{seed}/late/goals.json"))["goals"]
    return {"goals": paper + envelope + late}


goals = {5: seed_goals(5), 6: seed_goals(6)}
check(any(g["id"].startswith("envelope_") for g in goals[5]["goals"]), "no envelope goal")
check(any(g["id"].startswith("late_") for g in goals[5]["goals"]), "no late goal")
suites = {5: json.load(open(out / "seed-5/suite/suite.json")), 6: json.load(open(out / "seed-6/suite/suite.json"))}


def policy(seed, case, field):
    return next(c for c in suites[seed]["cases"] if c["name"] == case)["results"]["policy"][field]


# Each seed's figures are its suite's: straight from suite.json for these.
direct = {
    "helix3d": lambda s: policy(s, "helix3d", "position_rmse_m") * 1e3,
    "constant": lambda s: policy(s, "constant", "position_rmse_m") * 1e3,
    "mismatch": lambda s: policy(s, "mismatch", "position_rmse_m") * 1e3,
    "impulse_recovery": lambda s: policy(s, "impulse", "recovery_points"),
    "impulse_peak": lambda s: policy(s, "impulse", "peak_in_window_m") * 1e3,
    "frequency": lambda s: suites[s]["largest_cycles_under_1mm"]["policy"],
    "shapes": lambda s: max(policy(s, c, "position_rmse_m") for c in ("circle2d", "circle3d", "curve3d", "curve2d"))
    * 1e3,
}
ids = [g["id"] for g in goals[5]["goals"]]
check([r["id"] for r in sweep["goals"]] == ids, "goal ids")


def rank(v, comparison):
    inf = float("inf")
    if comparison == ">=":
        return -v if v is not None else inf
    return v if v is not None else inf


for i, row in enumerate(sweep["goals"]):
    gid = row["id"]
    for j, seed in enumerate((5, 6)):
        g = goals[seed]["goals"][i]
        check(row["values"][j] == g["value"], f"{gid}: seed {seed}'s value {row['values'][j]} != goals.json {g['value']}")
        check(row["seeds_met"][j] == g["met"], f"{gid}: seed {seed}'s met")
        check(row["thresholds"][j] == g["threshold"], f"{gid}: seed {seed}'s threshold")
        if gid in direct:
            v = direct[gid](seed)
            check(row["values"][j] == v, f"{gid}: seed {seed}'s value {row['values'][j]} != suite.json's {v}")
    values = sorted(row["values"], key=lambda v: rank(v, row["comparison"]))
    median = None if None in values else (values[0] + values[1]) / 2
    check(row["median"] == median, f"{gid}: median {row['median']} != {median}")
    check(row["worst"] == values[-1], f"{gid}: worst {row['worst']} != {values[-1]}")
    met = sum(1 for s in (5, 6) if goals[s]["goals"][i]["met"])
    check(row["met"] == met and row["of"] == 2, f"{gid}: met {row['met']} of {row['of']}, expected {met} of 2")

all_met = sum(1 for s in (5, 6) if all(g["met"] for g in goals[s]["goals"]))
check(sweep["all_goals"] == {"met": all_met, "of": 2}, f"all goals {sweep['all_goals']}")
# The median seed of two: the better, by goals met, then helix3d RMSE, then name.
key = {s: (-sum(g["met"] for g in goals[s]["goals"]), goals[s]["goals"][0]["value"], f"seed {s}") for s in (5, 6)}
best = min((5, 6), key=lambda s: key[s])
check(sweep["median_seed"] == f"seed {best}", f"median seed {sweep['median_seed']}, expected seed {best}")

# Training: env steps from metrics.csv, endings from stages.json.
for entry, seed in zip(sweep["seeds"], (5, 6)):
    rows = list(csv.DictReader(open(out / f"seed-{seed}/train/metrics.csv")))
    t = entry["training"]
    check(t["training_steps"] == sum(int(r["steps"]) for r in rows), f"seed {seed}: training steps")
    check(t["check_steps"] == sum(int(r["evaluation_steps"]) for r in rows), f"seed {seed}: check steps")
    check(abs(t["wall_seconds"] - float(rows[-1]["wall_seconds"])) < 1e-9, f"seed {seed}: wall seconds")
    stages = json.load(open(out / f"seed-{seed}/train/stages.json"))["stages"]
    check([s["ending"] for s in t["stages"]] == [s["ending"] for s in stages], f"seed {seed}: stage endings")
    check([s["episodes"] for s in t["stages"]] == [sum(1 for r in rows if r["stage"] == st) for st in ("1", "2")],
          f"seed {seed}: episodes per stage")
    check(entry["goals_met"] == sum(g["met"] for g in goals[seed]["goals"]), f"seed {seed}: goals met")

md = (out / "sweep.md").read_text()
for gid in ids + ["all goals"]:
    check(f"| {gid} |" in md, f"sweep.md has no row '{gid}'")
check("## Training" in md, "sweep.md has no training table")
if errors:
    print("\n".join(errors))
    sys.exit(1)
print("sweep.json agrees with the seeds")
EOF

[[ $failures -eq 0 ]] || { echo "$failures failure(s)" >&2; exit 1; }
echo "all passed"
