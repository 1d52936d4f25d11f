#!/usr/bin/env python3
"""Idle twins in one DDS domain: what a fleet costs before it does anything.

    scripts/bench-fleet-idle.py                    # 64 twins on domain 140
    scripts/bench-fleet-idle.py --twins 16 --domain 141 --build-dir build

Starts N `twin_service` processes at once (twin ids fleet0..fleetN-1) and
prints, as figures:
  - settle time: from the start of the first process until a `twinctl list`
    (each a new participant, --timeout 10 s) shows all N;
  - newcomer's discovery: once settled, the shortest `twinctl list
    --timeout T` (T in 1, 2, 5, 10, 20 s) that shows all N, and how many a
    2 s list shows;
  - resident memory per twin process (mean and max of /proc/PID/status
    VmRSS), and the same for a single twin alone in its domain (the baseline
    of the same run);
  - CPU per idle twin: user + system time of every twin over 10 s once
    settled (/proc/PID/stat), as a share of one core, and for the lone twin.
Every process it started is stopped at the end, also on Ctrl-C or failure.
"""

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

from armtwin_tools.procs import cpu_seconds, rss_kb, start, stop

ROOT = Path(__file__).resolve().parent.parent


def start_twins(bin_dir, domain, ids, log_dir):
    return [start([bin_dir / "twin_service", "--twin", twin, "--domain", domain], log_dir / f"{twin}.log",
                  start_new_session=True) for twin in ids]


def listed(bin_dir, domain, timeout):
    out = subprocess.run([str(bin_dir / "twinctl"), "list", "--domain", str(domain), "--timeout", str(timeout)],
                         capture_output=True, text=True, timeout=timeout + 30).stdout
    return {line.split()[0] for line in out.splitlines()[1:] if line.strip()}


def idle_cpu_share(procs, window):
    before = [cpu_seconds(p.pid) for p in procs]
    time.sleep(window)
    after = [cpu_seconds(p.pid) for p in procs]
    return [(a - b) / window for a, b in zip(after, before)]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--twins", type=int, default=64, help="twins in the domain (default 64)")
    parser.add_argument("--domain", type=int, default=140, help="DDS domain id; the lone twin uses domain + 1")
    parser.add_argument("--build-dir", default=str(ROOT / "build"))
    parser.add_argument("--settle-limit", type=float, default=120.0, help="give up after this many seconds")
    args = parser.parse_args()
    if args.twins < 1 or not 0 <= args.domain <= 231:
        sys.exit("bench-fleet-idle.py: --twins must be >= 1 and --domain 0-231")
    bin_dir = Path(args.build_dir) / "bin"
    for exe in ("twin_service", "twinctl"):
        if not (bin_dir / exe).exists():
            sys.exit(f"bench-fleet-idle.py: no {bin_dir / exe} (build first)")
    log_dir = Path(os.environ.get("TMPDIR", "/tmp")) / f"bench-fleet-idle.{os.getpid()}"
    log_dir.mkdir(parents=True, exist_ok=True)
    procs = []
    try:
        # The baseline: one twin alone in its domain.
        lone = start_twins(bin_dir, args.domain + 1, ["lone"], log_dir)
        procs += lone
        if "lone" not in listed(bin_dir, args.domain + 1, 5):
            sys.exit("bench-fleet-idle.py: a lone twin did not answer within 5 s")
        time.sleep(3)  # past its 2 s of initial announcements
        lone_rss = rss_kb(lone[0].pid)
        lone_cpu = idle_cpu_share(lone, 10.0)[0]

        ids = [f"fleet{i}" for i in range(args.twins)]
        t0 = time.monotonic()
        fleet = start_twins(bin_dir, args.domain, ids, log_dir)
        procs += fleet
        settle = None
        while time.monotonic() - t0 < args.settle_limit:
            seen = listed(bin_dir, args.domain, 10)
            if set(ids) <= seen:
                settle = time.monotonic() - t0
                break
            dead = [i for i, p in zip(ids, fleet) if p.poll() is not None]
            if dead:
                sys.exit(f"bench-fleet-idle.py: twin(s) {', '.join(dead[:5])} exited (logs in {log_dir})")
        if settle is None:
            sys.exit(f"bench-fleet-idle.py: {len(seen)} of {args.twins} twins listed after {args.settle_limit:.0f} s")
        time.sleep(3)
        newcomer = None
        for timeout in (1, 2, 5, 10, 20):
            if set(ids) <= listed(bin_dir, args.domain, timeout):
                newcomer = timeout
                break
        quick = len(set(ids) & listed(bin_dir, args.domain, 2))
        rss = [rss_kb(p.pid) for p in fleet]
        cpu = idle_cpu_share(fleet, 10.0)

        print(f"idle twins in one domain: {args.twins} twin_service processes, {os.cpu_count()} cores")
        print(f"settle time (first start until a 10 s twinctl list shows all {args.twins}): {settle:.1f} s")
        print(f"newcomer's discovery once settled: shortest twinctl list --timeout showing all: "
              f"{newcomer if newcomer is not None else '> 20'} s; a 2 s list shows {quick} of {args.twins}")
        print(f"resident memory per twin: mean {sum(rss) / len(rss) / 1024:.1f} MB, max {max(rss) / 1024:.1f} MB; "
              f"a lone twin {lone_rss / 1024:.1f} MB (ratio {sum(rss) / len(rss) / lone_rss:.2f})")
        print(f"CPU per idle twin over 10 s: mean {100 * sum(cpu) / len(cpu):.2f} % of a core, "
              f"max {100 * max(cpu):.2f} %, all {args.twins} together {100 * sum(cpu):.1f} %; "
              f"a lone twin {100 * lone_cpu:.2f} %")
    finally:
        stop(procs)


if __name__ == "__main__":
    main()
