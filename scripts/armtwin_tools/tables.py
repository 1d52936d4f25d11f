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


def header(cells):
    """A markdown table's header and the rule under it, the rule's columns
    those of the header (a rule of fewer columns leaves the table as text)."""
    return [row(cells), rule(len(cells), compact=True)]


def malformed_tables(text):
    """The problems of `text`'s markdown tables, as "line N: ..." strings: a
    header without a rule under it, a rule or a row whose cells are not the
    header's count. Empty when every table is well formed."""
    problems, lines = [], text.splitlines()
    cells = lambda line: len(line.strip().strip("|").split("|"))
    i = 0
    while i < len(lines):
        if not lines[i].lstrip().startswith("|"):
            i += 1
            continue
        width = cells(lines[i])
        if i + 1 >= len(lines) or not set(lines[i + 1].replace("|", "").strip()) <= set("-: "):
            problems.append(f"line {i + 1}: a table header with no rule under it")
        j = i + 1
        while j < len(lines) and lines[j].lstrip().startswith("|"):
            if cells(lines[j]) != width:
                problems.append(f"line {j + 1}: {cells(lines[j])} cells under a header of {width}")
            j += 1
        i = j
    return problems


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
    c = sub.add_parser("check-tables", help="exit 1, naming each, if a markdown file's table is malformed")
    c.add_argument("files", nargs="+")
    a = p.parse_args(argv)
    if a.command == "check-tables":
        bad = [f"{f}: {problem}" for f in a.files for problem in malformed_tables(open(f).read())]
        print("\n".join(bad) if bad else f"every table of {len(a.files)} file(s) is well formed")
        return 1 if bad else 0
    print(median(a.values))
    return 0


if __name__ == "__main__":
    sys.exit(main())
