"""Process helpers of the benchmark scripts (bench-fleet-idle.py,
bench-fleet-scaling.py, bench-deploy.py): stopping what they started, reading CPU time,
writing a results file whole or not at all."""

import os
import signal
import subprocess
import time
from pathlib import Path

TICKS = os.sysconf("SC_CLK_TCK")


def stop(procs):
    """SIGTERM to every live process, then SIGKILL to any still there after 10 s."""
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
    deadline = time.monotonic() + 10
    for p in procs:
        try:
            p.wait(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def cpu_seconds(pid):
    """User + system CPU of a live process, s (0 once it is gone)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / TICKS


def write_atomic(path, text):
    """Writes `text` to `path` as util::AtomicFile does: a temporary beside it
    (NAME.tmp.PID), synced, renamed over it, the directory synced; a benchmark
    killed at any moment leaves the previous file whole."""
    path = Path(path)
    tmp = path.with_name(f"{path.name}.tmp.{os.getpid()}")
    with open(tmp, "w") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    fd = os.open(path.parent, os.O_RDONLY | os.O_DIRECTORY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
