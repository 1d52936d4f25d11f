#!/usr/bin/env python3
"""The training cost of runs, from their metrics.csv: per stage, episodes,
env steps (training, and the deterministic checks of evaluate_every), wall
time, and how the stage ended. One Markdown row per run and stage.

    scripts/training-cost.py runs/tuned-s1 runs/tuned-s2 ...
"""
import csv
import sys
from pathlib import Path


def stage_rows(run):
    rows = list(csv.DictReader(open(Path(run) / "metrics.csv")))
    if not rows:
        raise SystemExit(f"{run}: metrics.csv has no episodes")
    config = (Path(run) / "config.yaml").read_text()
    start = 0.0
    for stage in ("1", "2"):
        mine = [r for r in rows if r["stage"] == stage]
        if not mine:
            continue
        steps = sum(int(r["steps"]) for r in mine)
        checks = sum(int(r.get("evaluation_steps") or 0) for r in mine)
        end = float(mine[-1]["wall_seconds"])
        last = mine[-1]
        judged = last.get("evaluation_rmse_m") or ""
        rmse = float(judged) if judged else float(last["position_rmse_m"])
        yield stage, len(mine), steps, checks, end - start, rmse, bool(judged)
        start = end


def main(runs):
    print("| run | stage | episodes | env steps (training) | env steps (checks) | wall time | last RMSE |")
    print("|---|---|---|---|---|---|---|")
    for run in runs:
        total_steps = total_checks = 0
        total_time = 0.0
        for stage, episodes, steps, checks, seconds, rmse, judged in stage_rows(run):
            total_steps += steps
            total_checks += checks
            total_time += seconds
            kind = "policy alone" if judged else "training episode"
            print(f"| {Path(run).name} | {stage} | {episodes} | {steps:,} | {checks:,} | "
                  f"{seconds:.0f} s | {rmse * 1e3:.3f} mm ({kind}) |")
        print(f"| {Path(run).name} | all | | {total_steps:,} | {total_checks:,} | {total_time:.0f} s | |")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        raise SystemExit(__doc__)
    main(sys.argv[1:])
