#!/usr/bin/env bash
# Trains the same config twice, on the in-process twin and over DDS against a
# twin_service, and prints env steps/s of each and their wall-time ratio
# (the goal: DDS within 1.25x of in-process). Also checks that both
# runs trained the same, episode for episode (same seed, same inputs).
#   scripts/bench-transport.sh [CONFIG] [DOMAIN]
set -euo pipefail
cd "$(dirname "$0")/.."
config=${1:-configs/bench/transport.yaml}
domain=${2:-210}
bin=build/bin
out=$(mktemp -d)
# shellcheck source-path=SCRIPTDIR source=lib/procs.sh
source scripts/lib/procs.sh
trap 'procs_cleanup 10 "$out"' EXIT

# Sums training and evaluation steps and takes the last wall time from a run's
# metrics.csv; prints "steps seconds".
totals() {
  python3 - "$1" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
steps = sum(int(r["steps"]) + int(r["evaluation_steps"]) for r in rows)
print(steps, rows[-1]["wall_seconds"])
PY
}

"$bin/agent_service" train --config "$config" --in-process --domain "$domain" --out "$out/inproc" >"$out/inproc.log"
procs_start "$out/twin.log" "$bin/twin_service" --twin bench0 --domain "$domain"
"$bin/agent_service" train --config "$config" --twin bench0 --domain "$domain" --out "$out/dds" >"$out/dds.log"

read -r steps_in secs_in < <(totals "$out/inproc/metrics.csv")
read -r steps_dds secs_dds < <(totals "$out/dds/metrics.csv")
python3 - "$steps_in" "$secs_in" "$steps_dds" "$secs_dds" <<'PY'
import sys
si, ti, sd, td = int(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4])
print(f"in-process: {si} env steps in {ti:.2f} s = {si / ti:.0f} steps/s")
print(f"over DDS:   {sd} env steps in {td:.2f} s = {sd / td:.0f} steps/s")
print(f"wall-time ratio DDS / in-process = {td / ti:.3f} (goal <= 1.25)")
PY
# The learning columns (all but the times) must match.
cut_learning() { cut -d, -f1-10,13- "$1"; }
if cmp -s <(cut_learning "$out/inproc/metrics.csv") <(cut_learning "$out/dds/metrics.csv"); then
  echo "the two runs trained identically (metrics.csv equal but for wall times)"
else
  echo "error: the in-process and DDS runs differ" >&2
  diff <(cut_learning "$out/inproc/metrics.csv") <(cut_learning "$out/dds/metrics.csv") | head >&2
  exit 1
fi
