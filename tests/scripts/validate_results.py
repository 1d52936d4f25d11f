#!/usr/bin/env python3
"""Every result file under a directory is valid against its schema in
docs/schema/ (suite.json, goals.json, summary.json, sweep.json,
stages.json, best.json, timing.json, envelope.json, each by its file name). Prints one
line per invalid file, naming the key path; exits 1 if there is one, or if
no file was checked.

    validate_results.py SCHEMA_DIR DIR
"""

import json
import sys
from pathlib import Path

import jsonschema


def main():
    schema_dir, root = Path(sys.argv[1]), Path(sys.argv[2])
    validators = {}
    for path in schema_dir.glob("*.schema.json"):
        schema = json.loads(path.read_text())
        validators[path.name[: -len(".schema.json")] + ".json"] = jsonschema.Draft202012Validator(schema)
    checked = bad = 0
    for path in sorted(root.rglob("*.json")):
        validator = validators.get(path.name)
        if validator is None:
            continue
        checked += 1
        for error in validator.iter_errors(json.loads(path.read_text())):
            bad += 1
            where = "/".join(str(p) for p in error.absolute_path) or "(top)"
            print(f"{path}: {where}: {error.message}")
    print(f"validate_results: {checked} file(s) checked, {bad} error(s)")
    return 1 if bad or not checked else 0


if __name__ == "__main__":
    sys.exit(main())
