#!/usr/bin/env python3
"""scripts/report.py reads only documented keys. Every key it looks up in a
result (a string subscript or .get) must be a key of one of the schemas in
docs/schema/ (generated from the C++ types, checked by result_schema_test)
or a column of the CSV files it reads (metrics.csv, trace.csv, whose
headers are taken from the C++ sources that write them). A key report.py
reads that no type writes fails, naming the line.

    result_keys_test.py SOURCE_DIR
"""

import json
import re
import sys
from pathlib import Path

# x["key"] (not a list literal) and x.get("key") (not os.environ's).
KEY = re.compile(r"""(?:(?<=[\w\]\)])\[\s*|(?<!environ)\.get\(\s*)(['"])([A-Za-z_][A-Za-z0-9_]*)\1(?=\s*[\],])""")


def schema_keys(schema, keys):
    """Every property name anywhere in a schema."""
    if isinstance(schema, dict):
        for name, sub in schema.get("properties", {}).items():
            keys.add(name)
            schema_keys(sub, keys)
        for field in ("items", "additionalProperties"):
            if isinstance(schema.get(field), dict):
                schema_keys(schema[field], keys)
        for sub in schema.get("anyOf", []):
            schema_keys(sub, keys)
    return keys


def csv_columns(source, pattern):
    """The columns of a CSV header string constant in a C++ source."""
    m = re.search(pattern + r'\[\]\s*=\s*((?:\s*"[^"]*")+)', source)
    if not m:
        raise SystemExit(f"no {pattern} in the sources")
    header = "".join(re.findall(r'"([^"]*)"', m.group(1)))
    return set(c for c in header.replace(",", " ").split() if c)


def main():
    root = Path(sys.argv[1])
    schemas = sorted((root / "docs/schema").glob("*.schema.json"))
    if len(schemas) < 8:
        raise SystemExit(f"expected the 8 result schemas in docs/schema, found {len(schemas)}")
    keys = set()
    for path in schemas:
        schema_keys(json.loads(path.read_text()), keys)
    columns = csv_columns((root / "agent/train/run_directory.h").read_text(), "kMetricsHeader")
    evaluation = (root / "agent/experiments/evaluation.cc").read_text()
    columns |= csv_columns(evaluation, "kTraceHeader") | csv_columns(evaluation, "kDeployedColumns")
    allowed = keys | columns
    failures = []
    report = root / "scripts/report.py"
    read = set()
    for number, line in enumerate(report.read_text().splitlines(), 1):
        for m in KEY.finditer(line):
            key = m.group(2)
            read.add(key)
            if key not in allowed:
                failures.append(f"{report}:{number}: reads '{key}', which no result file's type writes")
    # The test can fail: the report does read results.
    for needed in ("position_rmse_m", "recovery_points", "better_baselines"):
        if needed not in read:
            failures.append(f"{report}: no longer reads '{needed}'? (update this test)")
    for f in failures:
        print(f)
    print(f"{len(read)} keys read by report.py, {len(failures)} undocumented")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
