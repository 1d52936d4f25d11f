#!/usr/bin/env python3
"""Every ctest test has exactly one kind label: unit, dds, scripts, browser
or container (tests/CMakeLists.txt says which is which), so that
`ctest -L KIND` runs each test under exactly one kind. A test with none, two
or an unknown one fails, named. It reads ctest's own listing of the build
directory, GoogleTest's discovered tests included.

    labels_test.py CTEST BUILD_DIR
"""

import json
import subprocess
import sys

KINDS = {"unit", "dds", "scripts", "browser", "container"}


def main():
    ctest, build_dir = sys.argv[1], sys.argv[2]
    listing = subprocess.run([ctest, "--test-dir", build_dir, "--show-only=json-v1"],
                             check=True, capture_output=True, text=True).stdout
    tests = json.loads(listing)["tests"]
    bad = []
    counts = {kind: 0 for kind in sorted(KINDS)}
    for test in tests:
        labels = []
        for prop in test.get("properties", []):
            if prop["name"] == "LABELS":
                labels = prop["value"]
        kinds = [label for label in labels if label in KINDS]
        if len(kinds) != 1 or len(labels) != 1:
            bad.append(f"{test['name']}: labels {labels or 'none'} (needs exactly one of {', '.join(sorted(KINDS))})")
        else:
            counts[kinds[0]] += 1
    for line in bad:
        print(line)
    print(f"{len(tests)} tests: " + ", ".join(f"{n} {kind}" for kind, n in counts.items()))
    return 1 if bad or not tests else 0


if __name__ == "__main__":
    sys.exit(main())
