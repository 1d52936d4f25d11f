#!/usr/bin/env python3
"""The layers' includes run one way: util -> sim -> agent (rl -> task ->
train -> experiments) -> services, and inside services the generic DDS
layer (services/dds/: util and Fast DDS only) under armtwin's protocol
(services/protocol/). Every #include "..." of the project's own headers is
checked against the layers its file may use; a file that reaches up (sim/
including agent/, agent/rl/ including agent/task/, services/dds/ including
the protocol, the IDL or sim/, ...) or a library below services that
includes a Fast DDS header fails, naming file and line.

    layers_test.py SOURCE_DIR
"""

import re
import sys
from pathlib import Path

# Each layer and the layers it may include (itself always).
ALLOWED = {
    "util": [],
    "sim": ["util"],
    "agent/rl": ["util"],
    "agent/task": ["util", "sim", "agent/rl"],
    "agent/train": ["util", "sim", "agent/rl", "agent/task"],
    "agent/experiments": ["util", "sim", "agent/rl", "agent/task", "agent/train"],
    "services/dds": ["util"],
    "services/protocol": ["util", "sim", "idl", "services/dds", "agent/rl", "agent/task", "agent/train",
                          "agent/experiments", "services/process.h"],
    # Known to the include check, to be refused where they are not allowed.
    "idl": [],
    "services/process.h": ["util"],
}
# Layers that may include Fast DDS.
DDS_LAYERS = ("services/dds", "services/protocol", "idl")
# Headers of the libraries that no layer below services may include.
DDS = re.compile(r"#include\s*<(fastdds|fastrtps|fastcdr)/")
INCLUDE = re.compile(r'#include\s*"([^"]+)"')


def layer_of(path):
    """The longest layer name that prefixes `path` (relative, POSIX)."""
    best = None
    for layer in ALLOWED:
        if (path == layer or path.startswith(layer + "/")) and (best is None or len(layer) > len(best)):
            best = layer
    return best


def main():
    root = Path(sys.argv[1])
    errors = []
    checked = 0
    for file in sorted(root.glob("**/*")):
        if file.suffix not in (".h", ".cc") or not file.is_file():
            continue
        rel = file.relative_to(root).as_posix()
        layer = layer_of(rel)
        if layer is None:
            continue
        checked += 1
        allowed = [layer] + ALLOWED[layer]
        for number, line in enumerate(file.read_text().splitlines(), 1):
            if DDS.search(line) and layer not in DDS_LAYERS:
                errors.append(f"{rel}:{number}: {layer} includes a DDS header: {line.strip()}")
            match = INCLUDE.search(line)
            if not match:
                continue
            target = layer_of(match.group(1))
            if target is not None and target not in allowed:
                errors.append(f"{rel}:{number}: {layer} may not include {target} ({match.group(1)}); "
                              f"it may include {', '.join(allowed)}")
    for error in errors:
        print(error)
    if checked < 40:
        print(f"layers_test: only {checked} files found under {root}: wrong source directory?")
        return 1
    print(f"layers_test: {checked} files, {len(errors)} includes against the layers")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
