"""What the benchmark scripts make of their figures: medians and ranges,
markdown tables, results files written whole or not at all.

    python3 -m armtwin_tools.tables median VALUE...

prints the median of the values: for an odd count the middle one as it was
given (so that "1.250" stays "1.250"), else the mean of the two middle ones.
"""

import argparse
import json
import os
import sys
from pathlib import Path


def median(values, key=float):
    """The median: the middle value itself (an odd count), or the mean of the
    two middle ones; `key` makes each a number (values given as text, say)."""
    v = sorted(values, key=key)
    n = len(v)
    return v[n // 2] if n % 2 else (key(v[n // 2 - 1]) + key(v[n // 2])) / 2


def stats(values):
    """{"median", "min", "max", "runs"} of the values that are not None, or
    None when there are none."""
    v = [x for x in values if x is not None]
    return {"median": median(v), "min": min(v), "max": max(v), "runs": len(v)} if v else None


def row(cells):
    """A markdown table row: | a | b | c |"""
    return "| " + " | ".join(str(c) for c in cells) + " |"


def rule(columns, compact=False):
    """The line under a markdown table's header: | --- | --- | or, compact,
    |---|---|."""
    return "|" + "---|" * columns if compact else row(["---"] * columns)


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


def write_json(path, data, indent=2):
    """`data` as JSON (indented, a final newline) into `path`, atomically."""
    write_atomic(path, json.dumps(data, indent=indent) + "\n")


def main(argv=None):
    p = argparse.ArgumentParser(prog="armtwin_tools.tables", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    m = sub.add_parser("median", help="the median of the values")
    m.add_argument("values", nargs="+")
    a = p.parse_args(argv)
    print(median(a.values))
    return 0


if __name__ == "__main__":
    sys.exit(main())
