"""Processes of the scripts: started with their logs, stopped whatever
happens, their CPU time.

    python3 -m armtwin_tools.procs stop [--grace S] [--parent PID] PID...

stops those processes as terminate() does (scripts/lib/procs.sh's
procs_stop runs it for the bash scripts; --parent: only the children of
PID, so that a pid recorded long ago and since reused by another process
is left alone).
"""

import argparse
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

TICKS = os.sysconf("SC_CLK_TCK")


def _stat_fields(pid):
    """The fields of /proc/PID/stat after the command name (state first), or
    None once the process is gone."""
    try:
        # The name, in parentheses, may hold spaces and parentheses itself.
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None


def alive(pid):
    """True while process `pid` runs: it exists and is not a zombie (one that
    has exited and waits for its parent to reap it counts as gone)."""
    fields = _stat_fields(pid)
    return fields is not None and fields[0] != "Z"


def _parent(pid):
    fields = _stat_fields(pid)
    return int(fields[1]) if fields else None


def _signal(pid, sig):
    try:
        os.kill(pid, sig)
    except (ProcessLookupError, PermissionError):
        pass


def terminate(pids, grace=10.0, parent=None):
    """SIGTERM to each live process of `pids`, then SIGKILL to any still
    running `grace` seconds later (checked every 0.1 s, so it returns as soon
    as all have exited). `pids` is a list of pids or a function that lists
    them, called afresh at each check (the processes of a network namespace,
    where a dying process's children may appear); with `parent`, only the
    children of that process are signalled. It reaps nothing: a process's
    parent does that."""
    listing = pids if callable(pids) else (lambda: pids)

    def running():
        return [p for p in listing() if alive(p) and (parent is None or _parent(p) == parent)]

    for pid in running():
        _signal(pid, signal.SIGTERM)
    deadline = time.monotonic() + grace
    while running() and time.monotonic() < deadline:
        time.sleep(0.1)
    for pid in running():
        _signal(pid, signal.SIGKILL)


def stop(procs, grace=10.0):
    """Stops the subprocess.Popen objects `procs` as terminate() does (SIGTERM,
    SIGKILL to any still there after `grace` s) and reaps them."""
    live = [p for p in procs if p.poll() is None]
    terminate([p.pid for p in live], grace)
    for p in live:
        p.wait()


def start(argv, log, **popen):
    """subprocess.Popen(argv) with its stdout and stderr to `log`: an open
    file, or a path it creates (the child keeps its own descriptor: the file
    is closed here once the child has it). Further keywords go to Popen, e.g.
    start_new_session=True."""
    if isinstance(log, (str, Path)):
        with open(log, "w") as f:
            return subprocess.Popen([str(a) for a in argv], stdout=f, stderr=subprocess.STDOUT, **popen)
    return subprocess.Popen([str(a) for a in argv], stdout=log, stderr=subprocess.STDOUT, **popen)


def wait_twin(bin_dir, domain, twin, log, timeout=60):
    """`twinctl wait` for `twin` on `domain` (up to `timeout` s), its output to
    the open file `log`; raises subprocess.CalledProcessError when the twin
    did not answer (its returncode is twinctl's exit code)."""
    subprocess.run([str(Path(bin_dir) / "twinctl"), "wait", "--twin", twin, "--domain", str(domain),
                    "--timeout", str(timeout)], check=True, stdout=log, stderr=subprocess.STDOUT)


def cpu_seconds(pid):
    """User + system CPU of a live process, s (0 once it is gone)."""
    fields = _stat_fields(pid)
    if fields is None:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / TICKS


def rss_kb(pid):
    """The resident set of a live process (VmRSS), kB; 0 once it is gone."""
    try:
        for line in open(f"/proc/{pid}/status"):
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    except OSError:
        pass
    return 0


def main(argv=None):
    p = argparse.ArgumentParser(prog="armtwin_tools.procs", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("stop", help="SIGTERM, then SIGKILL after --grace s")
    s.add_argument("--grace", type=float, default=10.0, help="seconds before SIGKILL (default 10)")
    s.add_argument("--parent", type=int, help="only the children of this process")
    s.add_argument("pids", nargs="*", help="the processes (anything else is skipped)")
    a = p.parse_args(argv)
    terminate([int(x) for x in a.pids if x.isdigit()], a.grace, a.parent)
    return 0


if __name__ == "__main__":
    sys.exit(main())
