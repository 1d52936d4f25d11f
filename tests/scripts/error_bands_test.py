#!/usr/bin/env python3
"""scripts/error-bands.py splits a trace's error by frequency as it says.

A trace with known parts (a steady 1 mm offset of the tip along x, a
0.5 mm sine at 10 Hz along y, a 2 mrad sine at 20 Hz at joint 2) must
come out with each part in its band and the bands adding up to the total;
a trace without the error columns is refused by name.

    error_bands_test.py SOURCE_DIR
"""

import math
import os
import subprocess
import sys
import tempfile

HEADER = "step,xd,yd,zd,x,y,z,position_error_m,e1,e2,e3,tau1,tau2,tau3,dist1,dist2,dist3"


def run(script, path):
    return subprocess.run([sys.executable, script, path, "--from", "0"], capture_output=True, text=True, timeout=60)


def main():
    script = os.path.join(sys.argv[1], "scripts", "error-bands.py")
    failures = []
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "trace.csv")
        with open(path, "w") as f:
            f.write(HEADER + "\n")
            for k in range(1000):  # 10 s at 100 Hz: every frequency here is a whole number of cycles
                t = k * 0.01
                dx, dy = 1e-3, 0.5e-3 * math.sin(2 * math.pi * 10 * t)
                e2 = 2e-3 * math.sin(2 * math.pi * 20 * t)
                f.write(f"{k},0.2,0,0.1,{0.2 + dx},{dy},0.1,{math.hypot(dx, dy)},0,{e2},0,0,0,0,0,0,0\n")
        done = run(script, path)
        if done.returncode != 0:
            print(f"error-bands failed: {done.stderr}")
            return 1
        table = {line[:10].strip(): [float(v) for v in line[10:].split()[:5]]
                 for line in done.stdout.splitlines()[1:]}
        peaks = {line[:10].strip(): line.split()[-2] for line in done.stdout.splitlines()[1:]}
        tip, e2 = table["tip, mm"], table["e2, mrad"]
        expect = [("tip total", tip[0], math.sqrt(1 + 0.125)), ("tip below 1 Hz", tip[1], 1.0),
                  ("tip 1-5 Hz", tip[2], 0.0), ("tip 5-15 Hz", tip[3], math.sqrt(0.125)), ("tip >= 15 Hz", tip[4], 0.0),
                  ("e2 total", e2[0], math.sqrt(2)), ("e2 >= 15 Hz", e2[4], math.sqrt(2)), ("e2 below 1 Hz", e2[1], 0.0)]
        for name, got, want in expect:
            if abs(got - want) > 2e-3:
                failures.append(f"{name}: {got} (expected {want:.3f})")
        if abs(sum(v * v for v in tip[1:]) - tip[0] ** 2) > 1e-2:
            failures.append(f"the tip's bands do not add up to its total: {tip}")
        if peaks["e2, mrad"] != "20.00":
            failures.append(f"e2's peak: {peaks['e2, mrad']} Hz (expected 20.00)")
        with open(path, "w") as f:
            f.write("step,x,y\n0,0,0\n")
        done = run(script, path)
        if done.returncode == 0 or "no column(s) z, xd, yd, zd, e1, e2, e3" not in done.stderr:
            failures.append(f"a trace without the error columns: exit {done.returncode}, {done.stderr.strip()}")
    for failure in failures:
        print(failure)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
