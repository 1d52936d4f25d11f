#!/usr/bin/env bash
# Writes a snapshot of what the built binaries produce for fixed seeds and
# inputs, with every wall-clock figure removed, and one SHA-256 per file in
# OUT/SHA256SUMS. Two snapshots of two builds are equal (diff -r, or the
# sums) exactly when a change kept the project's behaviour byte for byte:
# the refactoring check.
#
#   scripts/behaviour-snapshot.sh BUILD_DIR OUT [DOMAIN]
#
# What it runs (in-process, then over DDS on domain DOMAIN, default 230):
#   - a configs/smoke.yaml training (seed 3): policy.ckpt, checkpoint.ckpt,
#     best.ckpt, metrics.csv, stages.json, config.yaml;
#   - the same training on a fleet of two in-process twins;
#   - every shipped model evaluated on helix3d, and the default one under
#     scenarios/fig7_impulse.yaml and, a period late, under
#     fig8_constant: trace.csv and summary.json;
#   - the smoke training with every command a period late;
#   - each baseline controller on circle3d under fig8_constant;
#   - the paper suite of models/default.ckpt
#     (suite.json, goals.json, the traces) and a sweep over it;
#   - over a lockstep twin_service: the smoke training and one evaluation.
set -euo pipefail
cd "$(dirname "$0")/.."
[[ $# -ge 2 ]] || { echo "usage: behaviour-snapshot.sh BUILD_DIR OUT [DOMAIN]" >&2; exit 2; }
bin=$(cd "$1" && pwd)/bin
out=$2
domain=${3:-230}
[[ -x $bin/agent_service ]] || { echo "behaviour-snapshot: no $bin/agent_service" >&2; exit 2; }
[[ ! -e $out ]] || { echo "behaviour-snapshot: $out exists" >&2; exit 2; }
mkdir -p "$out/raw"
raw=$out/raw

pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; }
trap cleanup EXIT

agent() { "$bin/agent_service" "$@" > "$raw/log.txt" 2>&1 || { cat "$raw/log.txt" >&2; exit 1; }; }

agent train --config configs/smoke.yaml --in-process --out "$raw/train"
agent train --config configs/smoke.yaml --in-process --envs 2 --out "$raw/train_fleet"
for m in models/*.ckpt; do
  agent evaluate --policy "$m" --trajectory helix3d --in-process --out "$raw/eval_$(basename "$m" .ckpt)"
done
agent evaluate --policy models/default.ckpt --trajectory helix3d --scenario scenarios/fig7_impulse.yaml \
  --in-process --out "$raw/eval_impulse"
# A period late under a load: the lateness, its schedule and the increments'
# arithmetic at a gain other than 1, which on time nothing exercises.
agent evaluate --policy models/default.ckpt --trajectory helix3d --scenario scenarios/fig8_constant.yaml \
  --command-delay 0.01 --in-process --out "$raw/eval_late"
# A smoke training with every command a period late.
agent train --config configs/smoke.yaml --in-process --set 'stage1.command_delays=[0.01]' \
  --set 'stage2.command_delays=[0.01]' --out "$raw/train_late"
for c in pd pid ctc ctc-dob; do
  agent evaluate --controller "$c" --trajectory circle3d --scenario scenarios/fig8_constant.yaml \
    --in-process --out "$raw/baseline_$c"
done
agent evaluate --suite paper --policy models/default.ckpt --in-process --envs 2 --out "$raw/suite"
agent sweep "$raw/suite" --out "$raw/sweep"

"$bin/twin_service" --twin snap0 --domain "$domain" > "$raw/twin.log" 2>&1 &
pids+=($!)
"$bin/twinctl" wait --twin snap0 --domain "$domain" --timeout 20 > /dev/null
agent train --config configs/smoke.yaml --twin snap0 --domain "$domain" --out "$raw/train_dds"
agent evaluate --policy models/default.ckpt --trajectory circle3d --twin snap0 --domain "$domain" --out "$raw/eval_dds"

# Everything but the clock: JSON keys and CSV columns that hold times go.
python3 - "$raw" "$out" <<'EOF'
import csv, hashlib, io, json, os, re, sys
raw, out = sys.argv[1], sys.argv[2]
timed = re.compile(r"(wall|seconds|elapsed|per_second|_time$|^time$|timestamp|date)")
def strip(v):
    if isinstance(v, dict):
        return {k: strip(x) for k, x in v.items() if not timed.search(k)}
    if isinstance(v, list):
        return [strip(x) for x in v]
    if isinstance(v, str):
        return v.replace(raw, "RAW")
    return v
sums = []
for root, _, files in sorted(os.walk(raw)):
    for name in sorted(files):
        path = os.path.join(root, name)
        rel = os.path.relpath(path, raw)
        if name.endswith(".log") or name == "log.txt" or name.endswith(".png"):
            continue
        data = open(path, "rb").read()
        if name.endswith(".json"):
            data = (json.dumps(strip(json.loads(data)), indent=1, sort_keys=True) + "\n").encode()
        elif name.endswith(".csv"):
            rows = list(csv.reader(io.StringIO(data.decode())))
            keep = [i for i, h in enumerate(rows[0]) if not timed.search(h)] if rows else []
            buf = io.StringIO()
            w = csv.writer(buf, lineterminator="\n")
            for r in rows:
                w.writerow([r[i] for i in keep if i < len(r)])
            data = buf.getvalue().encode()
        elif name.endswith(".md") or name.endswith(".yaml"):
            data = data.decode().replace(raw, "RAW").encode()
        dest = os.path.join(out, "files", rel)
        os.makedirs(os.path.dirname(dest), exist_ok=True)
        open(dest, "wb").write(data)
        sums.append(f"{hashlib.sha256(data).hexdigest()}  {rel}")
open(os.path.join(out, "SHA256SUMS"), "w").write("\n".join(sums) + "\n")
print(f"behaviour-snapshot: {len(sums)} files in {out}/SHA256SUMS")
EOF
rm -rf "$raw"
