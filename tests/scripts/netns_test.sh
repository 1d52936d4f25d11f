#!/usr/bin/env bash
# Across "hosts" without multicast: three network namespaces joined by veth
# pairs to a bridge (in a fourth, the switch), multicast off and dropped
# (iptables) on every host's link,
# DDS on UDPv4 only (ARMTWIN_TRANSPORT=udp), discovery through the Fast DDS
# Discovery Server (ROS_DISCOVERY_SERVER):
#   ds       10.231.0.1  fast-discovery-server
#   twins    10.231.0.2  twin_service armA and armB
#   learner  10.231.0.3  agent_service train (armA), then evaluate (armB)
# Checks:
#   - without the server, a participant in the learner's namespace finds no
#     twin, not even one that discovers by multicast (no multicast crosses
#     the links), while in the twins' namespace that one is found;
#   - through the server the short training (configs/smoke.yaml) and the
#     evaluation succeed, and equal the one-host in-process results bit for
#     bit (policy.ckpt; summary.json's figures and trace.csv);
#   - every namespace, link and process is gone afterwards, also on failure
#     (the processes in each namespace are stopped before it is deleted).
# Needs root and `ip netns`; exits 77 (ctest: skipped) without them.
# Usage: netns_test.sh BUILD_DIR
set -uo pipefail

build_dir=$(cd "$1" && pwd)
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
bin=$build_dir/bin
domain=127

if [[ $(id -u) -ne 0 ]] || ! command -v ip >/dev/null || ! command -v iptables >/dev/null ||
  ! command -v fast-discovery-server >/dev/null; then
  echo "SKIP: needs root, iproute2, iptables and fast-discovery-server (fastdds-tools)"
  exit 77
fi

tag=at$$
ns_switch=${tag}_switch ns_ds=${tag}_ds ns_twins=${tag}_twins ns_learner=${tag}_learner
work=$(mktemp -d "${TMPDIR:-/tmp}/netns_test.XXXXXX")
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }

# shellcheck source-path=SCRIPTDIR source=../../scripts/lib/procs.sh
source "$root/scripts/lib/procs.sh"
cleanup() {
  # Every process in the namespaces (what this test started there, and
  # anything they started), then the namespaces: deleting one deletes the
  # veth ends in it, and their peers. Then the processes it recorded.
  armtwin_tools netns down "$tag"
  procs_cleanup 3 "$work"
}
trap cleanup EXIT

# --- the network ----------------------------------------------------------
# Any step failing here is the machine's (no CAP_SYS_ADMIN, no veth, no
# netfilter, as in an unprivileged container), not armtwin's: skipped.
# Multicast off and dropped on every host's link.
if ! armtwin_tools netns star "$tag" --subnet 10.231.0 --switch switch --multicast off ds:1 twins:2 learner:3 \
  2>"$work/netns.err"; then
  echo "SKIP: cannot build the test network here: $(tail -n 1 "$work/netns.err")"
  exit 77
fi

in_ns() {  # in_ns NS CMD...: CMD in NS, UDP only, a client of the server
  local ns=$1
  shift
  ip netns exec "$ns" env ARMTWIN_TRANSPORT=udp ROS_DISCOVERY_SERVER=10.231.0.1:11811 "$@"
}

# --- the services -----------------------------------------------------------
ip netns exec "$ns_ds" fast-discovery-server -i 0 -l 10.231.0.1 -p 11811 >"$work/ds.log" 2>&1 &
procs_track $!
# Started with ip netns exec itself (not through in_ns, a function, whose
# subshell would be what $! names): it execs its program, so $! is the
# service's own pid.
for twin in armA armB; do
  ip netns exec "$ns_twins" env ARMTWIN_TRANSPORT=udp ROS_DISCOVERY_SERVER=10.231.0.1:11811 \
    "$bin/twin_service" --twin "$twin" --domain $domain >"$work/twin_$twin.log" 2>&1 &
  procs_track $!
done
in_ns "$ns_learner" "$bin/twinctl" wait --twin armA --domain $domain --timeout 20 >"$work/wait.log" 2>&1 ||
  { fail "armA never answered through the server"; cat "$work/wait.log" >&2; }
in_ns "$ns_learner" "$bin/twinctl" wait --twin armB --domain $domain --timeout 20 >>"$work/wait.log" 2>&1 ||
  { fail "armB never answered through the server"; cat "$work/wait.log" >&2; }

# Without the server, nothing is found: multicast does not cross. armM, in
# the twins' namespace, discovers by multicast (no server) and is not found
# from the learner's namespace either.
ip netns exec "$ns_twins" env ARMTWIN_TRANSPORT=udp "$bin/twin_service" --twin armM --domain $domain \
  >"$work/twin_armM.log" 2>&1 &
procs_track $!
ip netns exec "$ns_twins" env ARMTWIN_TRANSPORT=udp "$bin/twinctl" wait --twin armM --domain $domain --timeout 20 \
  >>"$work/wait.log" 2>&1 || { fail "armM never answered in its own namespace"; cat "$work/wait.log" >&2; }
rc=0
ip netns exec "$ns_learner" env ARMTWIN_TRANSPORT=udp "$bin/twinctl" list --domain $domain --timeout 3 \
  >"$work/list_multicast.log" 2>&1 || rc=$?
[[ $rc -ne 0 ]] && grep -q "no twins found" "$work/list_multicast.log" ||
  { fail "a participant without the server found twins"; cat "$work/list_multicast.log" >&2; }

# --- training and evaluation across the namespaces -------------------------
config=$root/configs/smoke.yaml
in_ns "$ns_learner" "$bin/agent_service" train --config "$config" --twin armA --domain $domain \
  --out "$work/dds_train" >"$work/dds_train.log" 2>&1 || { fail "training across namespaces failed"; tail -n 20 "$work/dds_train.log" >&2; }
in_ns "$ns_learner" "$bin/agent_service" evaluate --policy "$work/dds_train/policy.ckpt" --trajectory helix3d \
  --twin armB --domain $domain --out "$work/dds_eval" >"$work/dds_eval.log" 2>&1 ||
  { fail "evaluation across namespaces failed"; tail -n 20 "$work/dds_eval.log" >&2; }

# The one-host results, in-process.
"$bin/agent_service" train --config "$config" --in-process --out "$work/local_train" >"$work/local_train.log" 2>&1 ||
  fail "in-process training failed"
"$bin/agent_service" evaluate --policy "$work/local_train/policy.ckpt" --trajectory helix3d --in-process \
  --out "$work/local_eval" >"$work/local_eval.log" 2>&1 || fail "in-process evaluation failed"

cmp -s "$work/dds_train/policy.ckpt" "$work/local_train/policy.ckpt" ||
  fail "the policy trained across namespaces differs from the in-process one"
cmp -s "$work/dds_eval/trace.csv" "$work/local_eval/trace.csv" ||
  fail "the evaluation's trace across namespaces differs from the in-process one"
/usr/bin/python3 - "$work/dds_eval/summary.json" "$work/local_eval/summary.json" >"$work/summary.log" 2>&1 <<'EOF' ||
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
keys = ["position_rmse_m", "max_position_error_m", "steps", "terminated", "limit_violation_steps"]
bad = [k for k in keys if a.get(k) != b.get(k)]
if bad:
    sys.exit("summary.json differs in " + ", ".join(f"{k}: {a.get(k)} against {b.get(k)}" for k in bad))
EOF
  { fail "summary.json differs"; cat "$work/summary.log" >&2; }

# --- cleanup leaves nothing -------------------------------------------------
started=("${PROCS_PIDS[@]}")
cleanup
trap - EXIT
for pid in "${started[@]}"; do
  kill -0 "$pid" 2>/dev/null && fail "process $pid ($(tr '\0' ' ' </proc/$pid/cmdline 2>/dev/null)) left running"
done
# Nor any child of theirs (this domain is this test's alone).
left=$(pgrep -f "(twin_service|agent_service|twinctl) .*--domain $domain( |$)" || true)
[[ -z "$left" ]] || fail "processes on domain $domain left running: $left"
pgrep -f "fast-discovery-server -i 0 -l 10.231.0.1" >/dev/null && fail "the Discovery Server was left running"
for ns in "$ns_switch" "$ns_ds" "$ns_twins" "$ns_learner"; do
  ip netns list | grep -qw "$ns" && fail "namespace $ns left behind"
done
ip link show | grep -q "${tag}v" && fail "a veth of the test is left in the host's namespace"

if [[ $failures -gt 0 ]]; then
  echo "netns_test: $failures failure(s)"
  exit 1
fi
echo "netns_test: ok"
