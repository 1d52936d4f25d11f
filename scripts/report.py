#!/usr/bin/python3
"""Writes SUITE_DIR/report.md and its figures (PNG, matplotlib) from what the
C++ wrote: SUITE_DIR/suite.json and the cases' trace.csv files
(`agent_service evaluate --suite paper`), and the training runs' metrics.csv.

    scripts/report.py SUITE_DIR [--training RUN_DIR] [--joint RUN_DIR] [--envelope DIR] [--late DIR] [--note TEXT]

--training: the sequential run whose policy the suite evaluated (its
metrics.csv and config.yaml); --joint: a non-sequential run to draw beside it
(Fig. 5); --envelope: an envelope suite's directory (its envelope.json,
`agent_service evaluate --suite envelope`): a section and a figure; --late: a
late suite's directory (its suite.json and goals.json, `agent_service evaluate
--suite late`): a section with its goals; --note: a
line for the report's header (e.g. "quick run").
Exits non-zero, naming the file, when an input is missing or malformed.
"""
import argparse
import csv
import json
import os
import platform
import subprocess
import sys
from pathlib import Path

import matplotlib
from armtwin_tools.tables import header, write_atomic

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

CONTROLLERS = [("policy", "policy"), ("pd", "PD+g"), ("pid", "PID+g"), ("ctc", "CTC"), ("ctc-dob", "CTC+DOB")]
# The envelope suite's default seed, which no training uses (agent/experiments/envelope_suite.h).
HELD_OUT_SEED = 1000
# The paper's claims, where it gives one.
PAPER = {
    "helix3d": "< 1 mm",
    "circle2d": "< 10 mm (stage 1)",
    "constant": "≈ 1.1 mm",
}


def fail(message):
    sys.exit(f"report.py: {message}")


def read_csv(path, columns):
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        fail(f"{path}: {e.strerror}")
    if not rows:
        fail(f"{path}: no rows")
    out = {c: [] for c in columns}
    for i, row in enumerate(rows, start=2):
        for c in columns:
            if c not in row:
                fail(f"{path}: no column '{c}'")
            try:
                out[c].append(float(row[c]) if row[c] != "" else float("nan"))
            except ValueError:
                fail(f"{path}:{i}: column '{c}' is not a number: {row[c]!r}")
    return out


def mm(x):
    return f"{x * 1e3:.3f}"


def cell(result):
    text = f"{mm(result['position_rmse_m'])} / {mm(result['max_position_error_m'])}"
    if result.get("terminated"):
        text += f" (left its limits at step {result['steps']})"
    elif result.get("limit_violation_steps", 0) > 0:
        text += (f" (outside the twin's limits for {result['limit_violation_steps']} steps from step "
                 f"{result['first_limit_violation_step']})")
    if "recovery_points" in result:
        rec = result["recovery_points"]
        text += (f", back under 1 mm for good {rec} points after the window" if rec is not None
                 else ", not back under 1 mm for 50 points")
        if "peak_in_window_m" in result:
            text += f", peak {mm(result['peak_in_window_m'])} in the window"
    if "rmse_from_step_m" in result:
        text += f", {mm(result['rmse_from_step_m'])} from point {result['rmse_from_step']}"
    return text


def plot_paths(case, suite_dir, figures):
    fig = plt.figure(figsize=(11, 4.5))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax2 = fig.add_subplot(1, 2, 2)
    drawn_desired = False
    for key, label in CONTROLLERS:
        if key not in case["results"]:
            continue
        t = read_csv(Path(case["results"][key]["dir"]) / "trace.csv", ["xd", "yd", "zd", "x", "y", "z"])
        if not drawn_desired:
            ax3.plot(t["xd"], t["yd"], t["zd"], "k--", lw=1, label="desired")
            ax2.plot([(x * x + y * y) ** 0.5 for x, y in zip(t["xd"], t["yd"])], t["zd"], "k--", lw=1,
                     label="desired")
            drawn_desired = True
        ax3.plot(t["x"], t["y"], t["z"], lw=0.8, label=label)
        ax2.plot([(x * x + y * y) ** 0.5 for x, y in zip(t["x"], t["y"])], t["z"], lw=0.8, label=label)
    ax3.set_xlabel("x (m)")
    ax3.set_ylabel("y (m)")
    ax3.set_zlabel("z (m)")
    ax2.set_xlabel("distance from the base axis (m)")
    ax2.set_ylabel("z (m)")
    ax2.set_aspect("equal", adjustable="datalim")
    ax2.legend(fontsize=8)
    fig.suptitle(f"{case['name']}: desired and actual tip paths")
    name = f"path_{case['name']}.png"
    fig.savefig(figures / name, dpi=90)
    plt.close(fig)
    return name


def plot_errors(case, suite_dir, figures):
    """Tip error against point for every controller, log scale, the case's disturbance windows shaded."""
    fig, ax = plt.subplots(figsize=(9, 3.5))
    last = 0.0
    for key, label in CONTROLLERS:
        if key not in case["results"]:
            continue
        t = read_csv(Path(case["results"][key]["dir"]) / "trace.csv", ["step", "position_error_m"])
        ax.plot(t["step"], [e * 1e3 for e in t["position_error_m"]], lw=0.8, label=label)
        last = max(last, t["step"][-1])
    # suite.json's windows: the scenario as it ran (end_step null: to the end).
    for i, w in enumerate(case.get("windows", [])):
        end = w["end_step"] if w["end_step"] is not None else last
        ax.axvspan(w["start_step"], end, color="orange", alpha=0.15, lw=0,
                   label="disturbance window" if i == 0 else None)
    ax.axhline(1.0, color="grey", lw=0.5, ls=":")
    ax.set_yscale("log")
    ax.set_xlabel("point")
    ax.set_ylabel("tip error (mm)")
    ax.legend(fontsize=8)
    ax.set_title(f"{case['name']}: error against point")
    name = f"error_{case['name']}.png"
    fig.savefig(figures / name, dpi=90, bbox_inches="tight")
    plt.close(fig)
    return name


def plot_frequency(cases, figures):
    sweep = sorted((c for c in cases if c["group"] == "frequency"), key=lambda c: int(c["trajectory"][7:]))
    if not sweep:
        return None
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for key, label in CONTROLLERS:
        if key not in sweep[0]["results"]:
            continue
        n = [int(c["trajectory"][7:]) for c in sweep]
        ax.plot(n, [c["results"][key]["position_rmse_m"] * 1e3 for c in sweep], "o-", ms=3, label=label)
    ax.axhline(1.0, color="grey", lw=0.5, ls=":")
    ax.set_yscale("log")
    ax.set_xlabel("cycles per rotation N (cycles:N)")
    ax.set_ylabel("RMSE (mm)")
    ax.legend(fontsize=8)
    ax.set_title("frequency sweep (Figs. 9-10)")
    fig.savefig(figures / "frequency.png", dpi=90, bbox_inches="tight")
    plt.close(fig)
    return "frequency.png"


def plot_training(runs, figures):
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 3.8))
    for label, run in runs:
        m = read_csv(Path(run) / "metrics.csv",
                     ["stage", "episode", "position_rmse_m", "return1", "return2", "evaluation_rmse_m"])
        for stage in (1, 2):
            idx = [i for i, s in enumerate(m["stage"]) if s == stage]
            if not idx:
                continue
            ep = [m["episode"][i] for i in idx]
            ax1.plot(ep, [m["position_rmse_m"][i] * 1e3 for i in idx], lw=0.7, label=f"{label}, stage {stage}")
            ax2.plot(ep, [m["return1"][i] + (m["return2"][i] if stage == 2 else 0.0) for i in idx], lw=0.7,
                     label=f"{label}, stage {stage}")
            # The checks of the policy alone (evaluate_every), which the threshold judges.
            checks = [i for i in idx if m["evaluation_rmse_m"][i] == m["evaluation_rmse_m"][i]]
            if checks:
                ax1.plot([m["episode"][i] for i in checks], [m["evaluation_rmse_m"][i] * 1e3 for i in checks], "k.",
                         ms=3, label=f"{label}, stage {stage}: policy alone")
    ax1.set_yscale("log")
    ax1.set_xlabel("episode")
    ax1.set_ylabel("training-episode RMSE (mm)")
    ax2.set_yscale("symlog")
    ax2.set_xlabel("episode")
    ax2.set_ylabel("return")
    ax1.legend(fontsize=7)
    fig.suptitle("training curves (Figs. 3b, 3c, 4b; Fig. 5 beside)")
    fig.savefig(figures / "training.png", dpi=90, bbox_inches="tight")
    plt.close(fig)
    return "training.png"


def machine():
    cpu = "unknown CPU"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{platform.system()} {platform.release()}, {os.cpu_count()} cores, {cpu}"


def commit():
    """The checkout's commit; in an image (no .git), the one it was built from (ARMTWIN_COMMIT)."""
    try:
        return subprocess.run(["git", "-C", str(Path(__file__).resolve().parent.parent), "rev-parse", "--short",
                               "HEAD"], capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        built_from = os.environ.get("ARMTWIN_COMMIT", "")
        if built_from and built_from != "unknown":
            return f"{built_from} (the image's build)"
        return "unknown (not a git checkout)"


def goal_table(rows):
    """A table of judged goals (goals.json's or envelope.json's `goals`)."""
    return [*header(["goal", "figure", "the figure against the goal", "met"])] + [
        f"| {g['id']} | {g['figure']} | {g['detail']} | {'met' if g['met'] else '**MISSED**'} |" for g in rows]


def goals(suite_dir, suite, baselines=True):
    """The goals table and (with `baselines`) the better-baselines sentences from goals.json
    (agent/experiments/goals.h)."""
    if not suite["policy"]:
        return ["- no policy was evaluated: the goals are the policy's"]
    path = suite_dir / "goals.json"
    if not path.exists():
        return [f"- no goals.json in {suite_dir}: `agent_service goals {suite_dir}` judges and writes it"]
    try:
        doc = json.load(open(path))
        rows = doc["goals"]
    except (OSError, json.JSONDecodeError, KeyError) as e:
        fail(f"{path}: {e}")
    met = sum(1 for g in rows if g["met"])
    lines = [f"{met} of {len(rows)} goals met (`goals.json`; judged by `agent_service goals`).", "",
             *goal_table(rows)]
    lines += [""] + [f"- {g['id']}: {g['description']}" for g in rows]
    if not baselines:
        return lines
    better = doc.get("better_baselines", [])
    lines += ["", "Where a baseline does better than the policy on a disturbed or drifted case:", ""]
    lines += [f"- {b['sentence']}." for b in better] if better else ["- none: the policy is best on every one."]
    return lines


def envelope_section(env_dir, figures):
    """The envelope suite's figures per controller, its goals, and the RMSE's distribution (a CDF)."""
    path = Path(env_dir) / "envelope.json"
    try:
        env = json.load(open(path))
    except (OSError, json.JSONDecodeError) as e:
        fail(f"{path}: {e}")
    figs = env["controllers"]
    lines = ["", "## The load envelope", "",
             f"{env['scenarios']} scenarios drawn from the envelope (seed {env['seed']}"
             f"{', the held-out one' if env['seed'] == HELD_OUT_SEED else ''}) on "
             f"`{env['trajectory']}`: each controller's position RMSE over them, mm (`{path}`).", "",
             *header(["controller", "median", "p90", "worst", "scenarios outside the limits"])]
    for key, label in CONTROLLERS:
        if key in figs:
            f = figs[key]
            lines.append(f"| {label} | {mm(f['median_m'])} | {mm(f['p90_m'])} | {mm(f['worst_m'])} | "
                         f"{f['limit_violation_scenarios']} |")
    share = env.get("policy_better_than_pid_fraction")
    if share is not None:
        lines += ["", f"The policy's RMSE is below PID+g's on {share * 100:.1f} % of the scenarios."]
    if env.get("goals"):
        met = sum(1 for g in env["goals"] if g["met"])
        lines += ["", f"{met} of {len(env['goals'])} envelope goals met.", "", *goal_table(env["goals"])]
    fig, ax = plt.subplots(figsize=(7, 4))
    for key, label in CONTROLLERS:
        values = sorted(r["position_rmse_m"] * 1e3 for r in env["rows"] if r["controller"] == key)
        if values:
            ax.step(values, [(i + 1) / len(values) for i in range(len(values))], where="post", label=label)
    ax.set_xscale("log")
    ax.set_xlabel("position RMSE (mm)")
    ax.set_ylabel("share of scenarios at or below")
    ax.set_title("the load envelope: RMSE over the scenarios")
    ax.legend(fontsize=7)
    fig.savefig(figures / "envelope.png", dpi=90, bbox_inches="tight")
    plt.close(fig)
    return lines + ["", "![the envelope's RMSE distribution](figures/envelope.png)"]


def late_section(late_dir):
    """The late suite: each case's RMSE per controller one period late, and its goals."""
    path = Path(late_dir) / "suite.json"
    try:
        late = json.load(open(path))
    except (OSError, json.JSONDecodeError) as e:
        fail(f"{path}: {e}")
    delay = late.get("command_delay_s")
    lines = ["", "## One period late", "",
             f"Every command acting {delay * 1e3:g} ms late (`{path}`): position RMSE / max error in mm." if delay
             else f"The late suite (`{path}`): position RMSE / max error in mm.", "",
             *header(["case"] + [label for _, label in CONTROLLERS])]
    for c in late["cases"]:
        cells = [cell(c["results"][k]) if k in c["results"] else "—" for k, _ in CONTROLLERS]
        lines.append(f"| {c['name']} | " + " | ".join(cells) + " |")
    return lines + [""] + goals(Path(late_dir), late, baselines=False)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("suite_dir")
    ap.add_argument("--training")
    ap.add_argument("--joint")
    ap.add_argument("--envelope")
    ap.add_argument("--late")
    ap.add_argument("--note", default="")
    a = ap.parse_args()
    suite_dir = Path(a.suite_dir)
    try:
        suite = json.load(open(suite_dir / "suite.json"))
    except (OSError, json.JSONDecodeError) as e:
        fail(f"{suite_dir / 'suite.json'}: {e}")
    figures = suite_dir / "figures"
    figures.mkdir(exist_ok=True)
    cases = suite["cases"]
    by_name = {c["name"]: c for c in cases}
    out = [f"# armtwin: the paper suite", ""]
    if a.note:
        out += [f"**{a.note}**", ""]
    out += [f"- machine: {machine()}", f"- commit: {commit()}", f"- environment: {suite['environment']}",
            f"- policy: {suite['policy'] or '(none: the baselines only)'}",
            f"- suite wall time: {suite['wall_seconds']:.1f} s"]
    if a.training:
        cfg = Path(a.training) / "config.yaml"
        m = read_csv(Path(a.training) / "metrics.csv", ["stage", "steps", "wall_seconds"])
        seed = next((l.split(":", 1)[1].strip() for l in open(cfg) if l.startswith("seed:")), "?")
        episodes = {s: sum(1 for x in m["stage"] if x == s) for s in (1, 2)}
        out += [f"- training: `{a.training}` (config `{cfg}`, seed {seed}): stage 1 {episodes[1]} episodes, "
                f"stage 2 {episodes[2]} episodes (the paper: 158 and 458), {int(sum(m['steps'])):,} env steps, "
                f"{m['wall_seconds'][-1]:.0f} s"]
    out += ["", "## Results", "",
            "Position RMSE / max error in mm over each case, the same twin, trajectory and disturbance for every "
            "controller.", "",
            *header(["case"] + [label for _, label in CONTROLLERS] + ["the paper"])]
    for c in cases:
        if c["group"] == "frequency":
            continue
        cells = [cell(c["results"][k]) if k in c["results"] else "—" for k, _ in CONTROLLERS]
        out.append(f"| {c['name']} | " + " | ".join(cells) + f" | {PAPER.get(c['name'], '')} |")
    largest = suite["largest_cycles_under_1mm"]
    out.append("| frequency: largest cycles:N under 1 mm | " +
               " | ".join(str(largest[k]) if k in largest else "—" for k, _ in CONTROLLERS) + " | 16 |")
    out += ["", "## Goals (the policy)", ""] + goals(suite_dir, suite)
    if a.envelope:
        out += envelope_section(a.envelope, figures)
    if a.late:
        out += late_section(a.late)
    out += ["", "## Figures", ""]
    for c in cases:
        if c["group"] in ("tracking", "shapes", "mismatch"):
            out.append(f"![{c['name']} paths](figures/{plot_paths(c, suite_dir, figures)})")
        if c["group"] in ("disturbance", "mismatch"):
            out.append(f"![{c['name']} error](figures/{plot_errors(c, suite_dir, figures)})")
    freq = plot_frequency(cases, figures)
    if freq:
        out.append(f"![frequency sweep](figures/{freq})")
    runs = [(label, r) for label, r in (("sequential", a.training), ("non-sequential", a.joint)) if r]
    if runs:
        out.append(f"![training curves](figures/{plot_training(runs, figures)})")
    write_atomic(suite_dir / "report.md", "\n".join(out) + "\n")
    print(f"report: {suite_dir / 'report.md'}")


if __name__ == "__main__":
    main()
