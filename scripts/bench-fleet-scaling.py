#!/usr/bin/env python3
"""A fleet's training speed: env steps per second and wall time to the
stage thresholds with 1, 2, 4 and 8 twins, in-process and over DDS, with
where the time of an env step goes.

    scripts/bench-fleet-scaling.py                       # 1 2 4 8 twins, both modes, configs/default.yaml, seed 1
    scripts/bench-fleet-scaling.py --twins "1 4" --modes dds --updates "1 1/N" --seed 2
    scripts/bench-fleet-scaling.py --set stage1.max_episodes=50 --set stage2.max_episodes=2   # a smoke run
    scripts/bench-fleet-scaling.py --summarize runs/fleet-s1 runs/fleet-s2 runs/fleet-s3   # median, worst over seeds

Each configuration is a whole `agent_service train` (--twins over DDS, each
twin its own lockstep twin_service on --domain; --in-process --envs N in
one process) under --scenario's loads, run one after the other. From each
run it reads:
  - metrics.csv: env steps (training episodes and checks), the wall time at
    which each stage ended, and whether it ended on its threshold
    (stages.json);
  - timing.json: the learner's time per env step, split into the actors
    (act), sending the commands (send: in-process this is the twin's
    integration itself), the gradient updates (update), waiting for the
    states (receive: over DDS the round trip the updates did not hide) and
    the rest (observe: rewards, limits, storing transitions);
  - CPU time (user + system, /proc and wait4) of the learner and, over DDS,
    of all twin processes, per env step.
--updates takes per-env-step ratios: "1" (pairN.updates_per_step 1, the
config's default, the same updates per transition however many twins) or
"1/N" (one N-th: the updates of one lockstep step stay those of one twin).
Prints a markdown table and writes it, with the raw figures
(bench.json), to --out. Every process it started is stopped at the end,
also on Ctrl-C or failure.

--summarize reads the bench.json of earlier runs (one directory per seed,
say) and prints, for each mode, fleet size and update ratio, the median
and the worst over them of the wall time and env steps to each stage's
end, how many ended on their threshold, and the env steps per second.
"""

import argparse
import csv
import json
import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

from armtwin_tools import procs
from armtwin_tools.procs import cpu_seconds, stop, wait_twin
from armtwin_tools.tables import median, rule, write_atomic, write_json

ROOT = Path(__file__).resolve().parent.parent


def wait_for(bin_dir, domain, twin, log):
    try:
        wait_twin(bin_dir, domain, twin, log)
    except subprocess.CalledProcessError as e:
        raise SystemExit(f"twin '{twin}' did not answer on domain {domain} (twinctl wait exit {e.returncode})")


def ratio_value(text, n):
    if text == "1":
        return 1.0
    if text == "1/N":
        return 1.0 / n
    raise SystemExit(f"--updates: '{text}' is neither 1 nor 1/N")


def read_run(run):
    rows = list(csv.DictReader(open(run / "metrics.csv")))
    if not rows:
        raise SystemExit(f"{run}: metrics.csv has no episodes")
    stage_end = {}
    for r in rows:
        stage_end[int(r["stage"])] = float(r["wall_seconds"])
    stages = json.load(open(run / "stages.json"))["stages"]
    reached = {s["stage"]: s["reached_threshold"] for s in stages}
    train_steps = sum(int(r["steps"]) for r in rows)
    check_steps = sum(int(r["evaluation_steps"] or 0) for r in rows)
    # Env steps (training and checks) up to the end of each stage.
    stage_end_steps = {}
    so_far = 0
    for r in rows:
        so_far += int(r["steps"]) + int(r["evaluation_steps"] or 0)
        stage_end_steps[int(r["stage"])] = so_far
    episodes = {s: sum(1 for r in rows if int(r["stage"]) == s) for s in (1, 2)}
    return {
        "episodes": episodes,
        "train_steps": train_steps,
        "check_steps": check_steps,
        "stage_end_seconds": stage_end,
        "stage_end_steps": stage_end_steps,
        "reached_threshold": reached,
        "timing": json.load(open(run / "timing.json")),
    }


def run_one(a, bin_dir, mode, n, updates, out):
    run = out / f"{mode}-{n}-{updates.replace('/', 'per')}"
    logs = run.parent / (run.name + "-logs")
    logs.mkdir(parents=True, exist_ok=True)
    ids = [f"fleet{k}" for k in range(n)]
    ratio = ratio_value(updates, n)
    args = [str(bin_dir / "agent_service"), "train", "--config", a.config, "--seed", str(a.seed), "--domain",
            str(a.domain), "--out", str(run), "--set", f"pair1.updates_per_step={ratio!r}", "--set",
            f"pair2.updates_per_step={ratio!r}", "--timeout", "60"]
    if a.scenario != "none":
        args += ["--scenario", a.scenario]
    for kv in a.set:
        args += ["--set", kv]
    twins = []
    try:
        if mode == "dds":
            for twin in ids:
                twins.append(procs.start([bin_dir / "twin_service", "--twin", twin, "--domain", a.domain,
                                          "--mode", "lockstep"], logs / f"{twin}.log", start_new_session=True))
            with open(logs / "wait.log", "w") as log:
                for twin in ids:
                    wait_for(bin_dir, a.domain, twin, log)
            args += ["--twins", ",".join(ids)]
        else:
            args += ["--in-process", "--envs", str(n)]
        twins_cpu0 = sum(cpu_seconds(p.pid) for p in twins)
        print(f"bench: {mode}, {n} twin(s), {updates} update(s) per env step: {' '.join(args)}", flush=True)
        start = time.monotonic()
        with open(logs / "train.log", "w") as log:
            agent = subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
            twins_cpu = twins_cpu0
            # wait4 reaps it with its CPU time; Popen must not reap it first.
            while True:
                twins_cpu = sum(cpu_seconds(p.pid) for p in twins)  # up to the last sample before the end
                pid, status, usage = os.wait4(agent.pid, os.WNOHANG)
                if pid == agent.pid:
                    agent.returncode = os.waitstatus_to_exitcode(status)
                    agent_cpu = usage.ru_utime + usage.ru_stime
                    break
                time.sleep(0.5)
            wall = time.monotonic() - start
        if agent.returncode != 0:
            raise SystemExit(f"training failed (exit {agent.returncode}); see {logs / 'train.log'}")
    finally:
        stop(twins)
    figures = read_run(run)
    figures.update({"seed": a.seed, "mode": mode, "twins": n, "updates": updates, "updates_per_env_step": ratio, "wall_seconds": wall,
                    "learner_cpu_seconds": agent_cpu, "twins_cpu_seconds": twins_cpu - twins_cpu0})
    return figures


def us_per_step(seconds, steps):
    return seconds / max(steps, 1) * 1e6


def table(results):
    head = ("| mode | twins | updates per env step | stage 1 ends | stage 2 ends | env steps (training + checks) "
            "| env steps/s | per env step, µs: act / send / update / receive / observe | learner CPU, µs a step "
            "| twins' CPU, µs a step |")
    lines = [head, rule(head.count("|") - 1, compact=True)]
    for r in results:
        t = r["timing"]
        s = t["seconds"]
        steps = t["env_steps"]
        total = r["train_steps"] + r["check_steps"]
        split = " / ".join(f"{us_per_step(s[k], steps):.0f}" for k in ("act", "send", "update", "receive", "observe"))
        ends = []
        for stage in (1, 2):
            if stage not in r["stage_end_seconds"]:
                ends.append("-")
                continue
            mark = "" if r["reached_threshold"].get(stage) else " (limit)"
            ends.append(f"{r['stage_end_seconds'][stage]:.0f} s, {r['episodes'][stage]} ep{mark}")
        twins_cpu = f"{us_per_step(r['twins_cpu_seconds'], total):.0f}" if r["mode"] == "dds" else "-"
        lines.append(f"| {r['mode']} | {r['twins']} | {r['updates']} | {ends[0]} | {ends[1]} | "
                     f"{r['train_steps']:,} + {r['check_steps']:,} | {total / r['wall_seconds']:.0f} | {split} | "
                     f"{us_per_step(r['learner_cpu_seconds'], total):.0f} | {twins_cpu} |")
    return "\n".join(lines)


def summarize(dirs):
    groups = {}
    for d in dirs:
        bench = Path(d) / "bench.json"
        if not bench.exists():
            raise SystemExit(f"--summarize: no {bench}")
        md = Path(d) / "bench.md"
        seed = re.search(r"seed (\d+)", md.read_text()) if md.exists() else None
        for r in json.loads(bench.read_text()):
            if "seed" not in r and seed:
                r["seed"] = int(seed.group(1))  # benched before bench.json kept the seed
            run = Path(d) / f"{r['mode']}-{r['twins']}-{r['updates'].replace('/', 'per')}"
            r.update(read_run(run))  # int-keyed stage figures (JSON made the keys strings), and the env steps at each stage end
            r["_dir"] = d
            groups.setdefault((r["mode"], r["twins"], r["updates"]), []).append(r)
    head = ("| mode | twins | updates per env step | runs | stage 1 threshold: wall, env steps (median; worst) "
            "| stage 2 threshold: wall, env steps (median; worst) | on threshold (stage 1, 2) | env steps/s (median; worst) |")
    lines = [head, rule(head.count("|") - 1, compact=True)]
    for (mode, n, updates), rs in sorted(groups.items(), key=lambda kv: (kv[0][2], kv[0][1], kv[0][0] != "in-process")):
        cells = []
        for stage in (1, 2):
            # A run whose stage ended on its episode limit never reached the
            # threshold: it counts as infinitely late, and shows as "never".
            wall, steps = [], []
            for r in rs:
                end = r["stage_end_seconds"].get(stage)
                on = r["reached_threshold"].get(stage)
                wall.append(end if end is not None and on else math.inf)
                n_steps = r["stage_end_steps"].get(stage)
                steps.append(n_steps if n_steps is not None and on else math.inf)
            show = lambda w, st: "never" if math.isinf(w) else f"{w:.0f} s, {st:,.0f}"  # noqa: E731
            cells.append(f"{show(median(wall), median(steps))}; {show(max(wall), max(steps))}")
        reached = [sum(1 for r in rs if r["reached_threshold"].get(stage))
                   for stage in (1, 2)]
        rates = [(r["train_steps"] + r["check_steps"]) / r["wall_seconds"] for r in rs]
        seeds = ", ".join(str(r.get("seed", r["_dir"])) for r in rs)
        lines.append(f"| {mode} | {n} | {updates} | {len(rs)} (seeds {seeds}) | {cells[0]} | {cells[1]} | "
                     f"{reached[0]}/{len(rs)}, {reached[1]}/{len(rs)} | {median(rates):.0f}; {min(rates):.0f} |")
    print("\n".join(lines))


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--twins", default="1 2 4 8", help="fleet sizes (default '1 2 4 8')")
    p.add_argument("--modes", default="in-process dds", help="in-process and/or dds (default both)")
    p.add_argument("--updates", default="1", help="updates per env step: '1' and/or '1/N' (default '1')")
    p.add_argument("--config", default="configs/default.yaml")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--scenario", default="scenarios/training_loads.yaml", help="loads to train under ('none')")
    p.add_argument("--set", action="append", default=[], help="KEY=VALUE for every training (repeatable)")
    p.add_argument("--domain", type=int, default=160)
    p.add_argument("--build-dir", default="build")
    p.add_argument("--out", default="runs/bench-fleet-scaling")
    p.add_argument("--summarize", nargs="+", metavar="DIR", help="summarize earlier runs' bench.json instead of running")
    a = p.parse_args()
    os.chdir(ROOT)
    if a.summarize:
        summarize(a.summarize)
        return
    bin_dir = Path(a.build_dir).resolve() / "bin"
    for exe in ("agent_service", "twin_service", "twinctl"):
        if not (bin_dir / exe).exists():
            raise SystemExit(f"no {bin_dir / exe}: build first")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    results = []
    for updates in a.updates.split():
        for n in [int(x) for x in a.twins.split()]:
            if updates == "1/N" and n == 1 and "1" in a.updates.split():
                continue  # the same run as "1"
            for mode in a.modes.split():
                if mode not in ("in-process", "dds"):
                    raise SystemExit(f"--modes: '{mode}' is neither in-process nor dds")
                results.append(run_one(a, bin_dir, mode, n, updates, out))
                write_json(out / "bench.json", results)
    text = table(results)
    header = (f"config {a.config}, seed {a.seed}, scenario {a.scenario}, sets {a.set or 'none'}; "
              f"{os.cpu_count()} cores\n\n")
    write_atomic(out / "bench.md", header + text + "\n")
    print(header + text)


if __name__ == "__main__":
    main()
