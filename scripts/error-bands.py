#!/usr/bin/env python3
"""The tracking error of an evaluation's trace.csv, split by frequency.

Prints, for the end effector (mm) and each joint (mrad), the RMS error in
each band (below 1 Hz, 1-5, 5-15 and 15 Hz to Nyquist), from step --from
on, and each joint's strongest frequency above 2 Hz: a slow tracking
error and a loop that rings show apart. The bands are orthogonal (an FFT
of the whole window, its mean kept in the lowest band), so their squares
add up to the total's.

    scripts/error-bands.py OUT/trace.csv [--from 100] [--period 0.01]
    scripts/error-bands.py SUITE/cases/helix3d/policy/trace.csv
"""

import argparse
import csv
import sys

import numpy as np

BANDS = [(0.0, 1.0), (1.0, 5.0), (5.0, 15.0), (15.0, float("inf"))]


def columns(path, names):
    try:
        f = open(path, newline="")
    except OSError as e:
        raise SystemExit(f"error-bands: cannot read {path}: {e.strerror}")
    with f:
        reader = csv.DictReader(f)
        missing = [n for n in names if n not in (reader.fieldnames or [])]
        if missing:
            raise SystemExit(f"error-bands: {path} has no column(s) {', '.join(missing)} (an evaluation's trace.csv has)")
        rows = [[float(r[n]) for n in names] for r in reader]
    return np.array(rows, dtype=float).reshape(-1, len(names))


def band_rms(signal, freqs, lo, hi):
    """RMS over the window of the part of `signal` (n x d) in [lo, hi) Hz, summed over its d columns."""
    spectrum = np.fft.rfft(signal, axis=0)
    spectrum[(freqs < lo) | (freqs >= hi)] = 0.0
    part = np.fft.irfft(spectrum, signal.shape[0], axis=0)
    return float(np.sqrt((part ** 2).sum(axis=1).mean()))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("trace", help="an evaluation's trace.csv")
    parser.add_argument("--from", dest="start", type=int, default=100, help="first row used (default 100: past the start)")
    parser.add_argument("--period", type=float, default=0.01, help="control period in s (default 0.01)")
    args = parser.parse_args()
    if args.start < 0 or args.period <= 0:
        raise SystemExit("error-bands: --from must be >= 0 and --period > 0")

    data = columns(args.trace, ["x", "y", "z", "xd", "yd", "zd", "e1", "e2", "e3"])
    tip, joints = data[:, 0:3] - data[:, 3:6], data[:, 6:9]
    if tip.shape[0] - args.start < 16:
        raise SystemExit(f"error-bands: {args.trace} has {tip.shape[0]} rows, too few past --from {args.start}")
    if not (np.isfinite(tip).all() and np.isfinite(joints).all()):
        raise SystemExit(f"error-bands: {args.trace} holds a value that is not finite")
    tip, joints = tip[args.start:], joints[args.start:]
    freqs = np.fft.rfftfreq(tip.shape[0], args.period)

    heads = ["total"] + [f"{lo:g}-{hi:g} Hz" if hi != float("inf") else f">= {lo:g} Hz" for lo, hi in BANDS]
    print(f"{'':10s}" + "".join(f"{h:>12s}" for h in heads) + f"{'peak > 2 Hz':>14s}")
    rows = [("tip, mm", tip, 1e3)] + [(f"e{j + 1}, mrad", joints[:, j:j + 1], 1e3) for j in range(3)]
    for name, signal, unit in rows:
        total = float(np.sqrt((signal ** 2).sum(axis=1).mean()))
        parts = [band_rms(signal, freqs, lo, hi) for lo, hi in BANDS]
        power = (np.abs(np.fft.rfft(signal - signal.mean(axis=0), axis=0)) ** 2).sum(axis=1)
        power[freqs <= 2.0] = 0.0
        peak = f"{freqs[int(np.argmax(power))]:.2f} Hz" if power.any() else "-"
        print(f"{name:10s}" + "".join(f"{v * unit:12.3f}" for v in [total] + parts) + f"{peak:>14s}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
