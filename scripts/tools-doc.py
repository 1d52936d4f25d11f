#!/usr/bin/env python3
"""docs/tools.md's option tables, written from the tools' own --help.

Every block between `<!-- options: TOOL [SUBCOMMAND] -->` and
`<!-- end options -->` in the document is replaced by what
`ARMTWIN_HELP_FORMAT=markdown BIN/TOOL [SUBCOMMAND] --help` prints (the
tool's options as a Markdown table, services/cli.h).

    scripts/tools-doc.py [--bin build/bin] [--check] [docs/tools.md]

--check changes nothing: it exits 1, naming each table that differs, when
the document is not what the tools say (the test `tools_doc` runs it).
"""

import argparse
import difflib
import os
import re
import subprocess
import sys

BLOCK = re.compile(r"(<!-- options: ([a-z_]+(?: [a-z_]+)?) -->\n)(.*?)(<!-- end options -->)", re.S)


def table(bin_dir, command):
    argv = [os.path.join(bin_dir, command[0])] + command[1:] + ["--help"]
    env = dict(os.environ, ARMTWIN_HELP_FORMAT="markdown")
    done = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=60)
    if done.returncode != 0 or not done.stdout.startswith("| option |"):
        raise SystemExit(f"tools-doc: {' '.join(command)} --help failed (exit {done.returncode}): {done.stderr}")
    return done.stdout


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("doc", nargs="?", default=os.path.join(here, "..", "docs", "tools.md"))
    parser.add_argument("--bin", default=os.path.join(here, "..", "build", "bin"), help="the built executables")
    parser.add_argument("--check", action="store_true", help="change nothing; exit 1 if a table differs")
    args = parser.parse_args()

    with open(args.doc, encoding="utf-8") as f:
        text = f.read()
    stale = []

    def replace(match):
        command = match.group(2).split()
        fresh = table(args.bin, command)
        if match.group(3) != fresh:
            stale.append((match.group(2), match.group(3), fresh))
        return match.group(1) + fresh + match.group(4)

    updated = BLOCK.sub(replace, text)
    if not BLOCK.search(text):
        raise SystemExit(f"tools-doc: {args.doc} has no <!-- options: TOOL --> block")
    if args.check:
        for name, old, new in stale:
            sys.stderr.write(f"tools-doc: the table of '{name}' differs from its --help:\n")
            sys.stderr.writelines(difflib.unified_diff(old.splitlines(True), new.splitlines(True), "docs", "--help"))
        if stale:
            sys.stderr.write("tools-doc: run scripts/tools-doc.py to write them\n")
            return 1
        return 0
    if updated != text:
        tmp = args.doc + ".tmp"
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(updated)
        os.replace(tmp, args.doc)
    print(f"tools-doc: {len(stale)} table(s) rewritten in {args.doc}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
