"""scripts/bench-loss.sh's table, from its times.csv (loss,run,find_s,replay_s):
per loss P, the median and worst wall time of a replay, their ratios to
P = 0's median, the median time to find the twin, and the share of the
datagrams the link dropped.

    python3 -m armtwin_tools.loss_bench TIMES_CSV --runs N --steps N P:RECEIVED:DROPPED...

one P:RECEIVED:DROPPED a loss, in the table's order (the link's counts
while that loss was measured); prints the table (table.md).
"""

import argparse
import csv
import datetime
import os
import sys

from .tables import median, row, rule


def table(times_csv, drops, runs, steps):
    """The table's text: `drops` is [(P, received, dropped)], P as given."""
    rows = list(csv.DictReader(open(times_csv)))
    # Losses compare as numbers ("0.10" is "0.1"), as the times were recorded.
    of = lambda p, key: [float(r[key]) for r in rows if float(r["loss"]) == float(p)]  # noqa: E731
    base = median(of(0, "replay_s"))
    lines = [row(["loss P", "replay, median (s)", "worst (s)", "median / P=0", "worst / P=0",
                  "find the twin, median (s)", "datagrams dropped"]), rule(7)]
    for p, received, dropped in drops:
        replays = of(p, "replay_s")
        m, worst = median(replays), max(replays)
        share = f"{dropped / received if received else 0:.3f} ({dropped} of {received})"
        lines.append(row([p, f"{m:.3f}", f"{worst:.3f}", f"{m / base:.2f}", f"{worst / base:.2f}",
                          f"{median(of(p, 'find_s')):.3f}", share]))
    cores = len(os.sched_getaffinity(0))
    day = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d")
    return "\n".join(lines) + f"\n\n{runs} replays of {steps} steps per P; {cores} cores; {day}\n"


def _drop(spec):
    p, received, dropped = spec.split(":")
    return p, int(received), int(dropped)


def main(argv=None):
    a = argparse.ArgumentParser(prog="armtwin_tools.loss_bench", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    a.add_argument("times_csv")
    a.add_argument("--runs", required=True)
    a.add_argument("--steps", required=True)
    a.add_argument("drops", nargs="+", type=_drop, metavar="P:RECEIVED:DROPPED")
    args = a.parse_args(argv)
    sys.stdout.write(table(args.times_csv, args.drops, args.runs, args.steps))
    return 0


if __name__ == "__main__":
    sys.exit(main())
