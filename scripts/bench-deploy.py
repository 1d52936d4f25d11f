#!/usr/bin/env python3
"""What deploying costs in accuracy: each controller deployed against a
realtime twin on its clock (`agent_service deploy`) beside its lockstep
evaluation on the same trajectory, and the default policy deployed with an
agent made slower and slower (`--agent-delay`), for the default policy and
for CTC with a disturbance observer.

    scripts/bench-deploy.py                                   # helix3d, the shipped policies and the baselines
    scripts/bench-deploy.py --delays "0 0.004 0.006 0.012" --realtime-priority 80
    scripts/bench-deploy.py --scenario scenarios/fig8_constant.yaml --out runs/bench-deploy-fig8

It starts one lockstep twin and --parallel realtime twins (twin_service on
--domain; with --realtime-priority N the realtime twins and the deploying
agents ask for SCHED_FIFO N and locked memory), runs the lockstep evaluations, then the
deployments, --parallel at a time, each on its own twin. From each
summary.json it reads the position RMSE, the stale periods and the command
latency percentiles. Prints a markdown table and writes it, with the raw
figures (bench.json), to --out. Every process it started is stopped at the
end, also on Ctrl-C or failure.
"""

import argparse
import json
import os
import subprocess
import time
from pathlib import Path

from armtwin_tools import procs, tables


def summary(out):
    return json.loads((Path(out) / "summary.json").read_text())


def controller_args(name):
    """`policy:FILE` or a baseline's name, as agent_service options."""
    if name.startswith("policy:"):
        return ["--policy", name[len("policy:"):]], Path(name[len("policy:"):]).stem
    return ["--controller", name], name


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--build", default="build")
    p.add_argument("--domain", type=int, default=136)
    p.add_argument("--trajectory", default="helix3d")
    p.add_argument("--scenario", default="")
    p.add_argument("--controllers", default="policy:models/default.ckpt policy:models/robust-s1.ckpt "
                   "policy:models/tuned-s1.ckpt pd pid ctc ctc-dob",
                   help="space-separated: policy:FILE or a baseline (pd, pid, ctc, ctc-dob)")
    p.add_argument("--delays", default="0.003 0.0045 0.006 0.012",
                   help="space-separated agent delays (s), beside 0, for the --delayed controllers")
    p.add_argument("--delayed", default="default ctc-dob",
                   help="space-separated names (a policy's file stem, or a baseline) deployed at every --delays")
    p.add_argument("--parallel", type=int, default=3, help="deployments at once, each on its own realtime twin")
    p.add_argument("--realtime-priority", type=int, default=0)
    p.add_argument("--out", default="runs/bench-deploy")
    a = p.parse_args()
    bin_dir = f"{a.build}/bin"
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    log = open(out / "bench.log", "w")
    started = []
    try:
        common = ["--domain", str(a.domain), "--trajectory", a.trajectory]
        if a.scenario:
            common += ["--scenario", a.scenario]
        started.append(procs.start([f"{bin_dir}/twin_service", "--twin", "lockstep", "--domain", a.domain], log))
        realtime = [f"rt{k}" for k in range(a.parallel)]
        rt_flags = ["--realtime-priority", str(a.realtime_priority), "--lock-memory"] if a.realtime_priority else []
        for twin in realtime:
            started.append(procs.start([f"{bin_dir}/twin_service", "--twin", twin, "--domain", a.domain,
                                        "--mode", "realtime"] + rt_flags, log))
        for twin in ["lockstep"] + realtime:
            procs.wait_twin(bin_dir, a.domain, twin, log)
        controllers = a.controllers.split()
        rows = []
        for c in controllers:
            args, name = controller_args(c)
            run = out / f"lockstep-{name}"
            subprocess.run([f"{bin_dir}/agent_service", "evaluate", *args, *common, "--twin", "lockstep",
                            "--out", str(run)], check=True, stdout=log, stderr=subprocess.STDOUT)
            rows.append({"controller": name, "args": args, "lockstep": summary(run)["position_rmse_m"]})
        delayed = [row for row in rows if row["controller"] in a.delayed.split()]
        jobs = [(row, 0.0) for row in rows] + [(row, float(d)) for row in delayed for d in a.delays.split()]
        results = []
        for start in range(0, len(jobs), a.parallel):
            batch = []
            for (row, delay), twin in zip(jobs[start:start + a.parallel], realtime):
                run = out / f"deploy-{row['controller']}-delay{delay * 1e3:g}ms"
                batch.append((row, delay, run, subprocess.Popen(
                    [f"{bin_dir}/agent_service", "deploy", *row["args"], *common, "--twin", twin,
                     "--agent-delay", str(delay), "--out", str(run)] + rt_flags, stdout=log,
                    stderr=subprocess.STDOUT)))
            for row, delay, run, proc in batch:
                if proc.wait() != 0:
                    raise RuntimeError(f"deploy of {row['controller']} (delay {delay} s) failed: see {out}/bench.log")
                s = summary(run)
                results.append({"controller": row["controller"], "agent_delay_s": delay,
                                "lockstep_rmse_m": row["lockstep"], "deployed_rmse_m": s["position_rmse_m"],
                                "stale_periods": s["stale_periods"], "steps": s["steps"],
                                "states_missed": s["states_missed"],
                                "latency_p50_s": s["command_latency_p50_s"],
                                "latency_p99_s": s["command_latency_p99_s"]})
        lines = [f"deploy vs lockstep on {a.trajectory}"
                 + (f" under {a.scenario}" if a.scenario else "")
                 + (f", realtime twins and agents at SCHED_FIFO {a.realtime_priority}, memory locked"
                    if a.realtime_priority else ", realtime twins and agents on the normal scheduler"),
                 "",
                 tables.row(["controller", "agent delay", "lockstep RMSE", "deployed RMSE", "ratio",
                             "stale periods", "latency p50", "latency p99"]),
                 tables.row(["---"] + ["---:"] * 7)]
        for r in results:
            lines.append(tables.row([
                r["controller"], f"{r['agent_delay_s'] * 1e3:g} ms", f"{r['lockstep_rmse_m'] * 1e3:.4f} mm",
                f"{r['deployed_rmse_m'] * 1e3:.4f} mm", f"{r['deployed_rmse_m'] / r['lockstep_rmse_m']:.3f}",
                f"{r['stale_periods']} of {r['steps']}", f"{r['latency_p50_s'] * 1e3:.3f} ms",
                f"{r['latency_p99_s'] * 1e3:.3f} ms"]))
        table = "\n".join(lines) + "\n"
        print(table)
        tables.write_atomic(out / "bench.md", table)
        tables.write_json(out / "bench.json", results)
    finally:
        procs.stop(started)
        log.close()


if __name__ == "__main__":
    main()
