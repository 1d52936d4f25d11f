#!/usr/bin/env python3
"""Every source file the build and the tests name is in the container's
build context: the test image (docker/Dockerfile) copies the tree through
.dockerignore, which leaves out docs/ and the README, so a test that reads
a file it excludes passes here and fails in the container. Each
`${PROJECT_SOURCE_DIR}/PATH` of the project's CMakeLists.txt files is
checked against .dockerignore's rules (the last pattern that matches the
path or one of its folders decides; `!` keeps it); one that is left out
fails, naming the file, the line and the rule. Without a .dockerignore
(inside the container, whose context leaves it out) it is skipped (77).

    context_test.py SOURCE_DIR
"""

import fnmatch
import re
import sys
from pathlib import Path


def rules(root):
    out = []
    for n, line in enumerate((root / ".dockerignore").read_text(encoding="utf-8").splitlines(), 1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        keep = line.startswith("!")
        pattern = line[1:] if keep else line
        out.append((keep, pattern.strip("/"), n))
    return out


def matches(pattern, path):
    # The path itself or one of its folders, as Docker's matcher does.
    parts = path.split("/")
    for i in range(1, len(parts) + 1):
        prefix = "/".join(parts[:i])
        if fnmatch.fnmatchcase(prefix, pattern):
            return True
        if pattern.startswith("**/") and fnmatch.fnmatchcase(prefix.split("/")[-1], pattern[3:]):
            return True
    return False


def excluded_by(path, rule_list):
    verdict = None
    for keep, pattern, n in rule_list:
        if matches(pattern, path):
            verdict = None if keep else (pattern, n)
    return verdict


def main():
    root = Path(sys.argv[1])
    if not (root / ".dockerignore").exists():
        # Inside the container the tree is the build context itself, and
        # .dockerignore is one of the files it leaves out: nothing to check.
        print(f"no {root / '.dockerignore'}: this tree is a build context already; skipped")
        return 77
    rule_list = rules(root)
    failures = []
    named = 0
    for cmake in sorted(root.rglob("CMakeLists.txt")):
        rel = cmake.relative_to(root).as_posix()
        if rel.startswith(("build", "runs")):
            continue
        for n, line in enumerate(cmake.read_text(encoding="utf-8").splitlines(), 1):
            for path in re.findall(r"\$\{PROJECT_SOURCE_DIR\}/([A-Za-z0-9_./-]+)", line):
                named += 1
                hit = excluded_by(path.rstrip("/"), rule_list)
                if hit:
                    failures.append(f"{rel}:{n}: {path} is left out of the container's build context "
                                    f"by .dockerignore:{hit[1]} ('{hit[0]}'); keep it with '!{path}'")
    if named == 0:
        failures.append("no ${PROJECT_SOURCE_DIR}/... path found in any CMakeLists.txt: the check saw nothing")
    for f in failures:
        print(f, file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
