#!/usr/bin/env bash
# Discovery Server or multicast: what discovery costs, in time and traffic.
#
# For each N (--participants) and each discovery mode it builds a small
# network of "hosts" (network namespaces, each with a veth pair to a bridge
# in a switch namespace, as tests/scripts/netns_test.sh does), DDS on UDPv4
# only (ARMTWIN_TRANSPORT=udp):
#   ds        10.232.0.1   fast-discovery-server (Discovery Server mode only)
#   twins1..H 10.232.0.2-  N idle lockstep twin_service processes (arm0..),
#                          spread round-robin over H hosts (--twin-hosts, 2)
#   observer  10.232.0.9   twinctl watch (one long-running observer), later a
#                          second one (the newcomer)
#   multicast: SIMPLE discovery, multicast on, every host routes 224.0.0.0/4
#              to its link, the bridge floods multicast to every port (no
#              snooping), no ROS_DISCOVERY_SERVER;
#   ds:        multicast off and dropped (iptables) on every host's link,
#              ROS_DISCOVERY_SERVER=10.232.0.1:11811 for every participant.
# One run: start the server (ds), then the observer; 3 s later start the N
# twins at once. Every process runs at nice 10. Figures:
#   - discover_s: from the moment the last twin is started until the observer
#     has received a status from every one of the N (the status topic is
#     transient-local, so a twin's status arrives as soon as the observer's
#     reader matches its writer: that is, once both have discovered each
#     other, participants and endpoints). Includes the twins' own start-up.
#   - newcomer_s: once settled, a second observer starts; the time until it
#     has heard every twin.
#     Not measured: the time until each twin has found every other. No twin
#     reads a topic another writes, so a twin shows nothing for it (and with
#     the server, twins are never told of each other).
#   - traffic, from /sys/class/net/pK/statistics/{rx,tx}_{packets,bytes} of
#     the veth ends in the switch namespace (pK's rx is what host K sent, its
#     tx what host K received; frames as on the wire, IP fragments each
#     counted), read before the twins start, at "all discovered", at the end
#     of the start-up (--settle s after all discovered) and after a
#     steady-state window (--steady s): so the start-up burst, the
#     steady-state rate, and the start-up's excess over that rate (the
#     one-off cost of discovery).
#   - the same datagrams split by destination port with iptables counters on
#     each host's OUTPUT to its link: discovery (metatraffic: SPDP multicast
#     7400+250*D, unicast metatraffic 7410+250*D+2*id, the server's 11811)
#     and user data (7401+250*D, 7411+250*D+2*id: the twins' status topic,
#     once a second to each observer, and its reliability traffic). iptables
#     counts datagrams before fragmentation, IP header included.
# The executables load the QoS profiles they find themselves (next to the
# binaries in ../share/armtwin/, else the source tree's services/qos/; the
# run's log line is in results.json); FASTRTPS_DEFAULT_PROFILES_FILE is
# unset for them.
# Each configuration is run --repeats times in a fresh network; the table
# has the median and the range. Every process, namespace, link and iptables
# rule is gone afterwards, also on failure or Ctrl-C. DDS domains 200-209.
#
# Usage: scripts/bench-discovery.sh [--bin DIR] [--out DIR]
#          [--participants "8 32"] [--repeats 3] [--steady 30] [--settle 10]
#          [--twin-hosts 2] [--modes "multicast ds"]
#   --bin   the twin_service and twinctl to run (default build/bin)
#   --out   where the raw figures go: results.json, table.md, logs (default
#           runs/bench-discovery)
# Needs root, iproute2 (ip netns), iptables and fast-discovery-server
# (fastdds-tools); exits 77 without them.
set -uo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bin=$root/build/bin
out=$root/runs/bench-discovery
participants="8 32"
repeats=3
steady=30
settle=10
twin_hosts=2
modes="multicast ds"
discover_timeout=180  # s: a run that has not discovered all by then fails

usage() { sed -n '/^# Usage:/,/^# Needs root/p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }
while [[ $# -gt 0 ]]; do
  case $1 in
    --bin) bin=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --participants) participants=$2; shift 2 ;;
    --repeats) repeats=$2; shift 2 ;;
    --steady) steady=$2; shift 2 ;;
    --settle) settle=$2; shift 2 ;;
    --twin-hosts) twin_hosts=$2; shift 2 ;;
    --modes) modes=$2; shift 2 ;;
    -h | --help) usage; exit 0 ;;
    *) echo "bench-discovery: unknown option '$1'" >&2; usage >&2; exit 1 ;;
  esac
done

if [[ $(id -u) -ne 0 ]] || ! command -v ip >/dev/null || ! command -v iptables-restore >/dev/null ||
  ! command -v fast-discovery-server >/dev/null; then
  echo "SKIP: needs root, iproute2, iptables and fast-discovery-server (fastdds-tools)"
  exit 77
fi
bin=$(cd "$bin" && pwd) || exit 1
for exe in twin_service twinctl; do
  [[ -x $bin/$exe ]] || { echo "bench-discovery: no $bin/$exe" >&2; exit 1; }
done
for n in $participants; do
  [[ $n =~ ^[0-9]+$ && $n -ge 1 && $n -le 200 ]] || { echo "bench-discovery: bad N '$n'" >&2; exit 1; }
done
for mode in $modes; do
  [[ $mode == multicast || $mode == ds ]] || { echo "bench-discovery: a mode is multicast or ds, not '$mode'" >&2; exit 1; }
done
n_configs=$(( $(wc -w <<<"$modes") * $(wc -w <<<"$participants") ))
[[ $n_configs -le 10 ]] || { echo "bench-discovery: at most 10 configurations (domains 200-209)" >&2; exit 1; }
[[ $twin_hosts =~ ^[1-6]$ ]] || { echo "bench-discovery: --twin-hosts is 1 to 6" >&2; exit 1; }
mkdir -p "$out" && out=$(cd "$out" && pwd) || exit 1
rm -rf "$out/runs" && mkdir -p "$out/runs"

# --- the network -------------------------------------------------------------
tag=bd$$
subnet=10.232.0
ds_port=11811
ns_switch=${tag}_sw
# Host k is namespace hosts[k] with address addrs[k] on eth0, plugged into
# switch port p<k>: 1 the server's (ds mode only), 2.. the twins', 9 the
# observer's.
hosts=() addrs=()
all_ns() { echo "${hosts[@]}" "$ns_switch"; }
stamper_pids=()

teardown() {
  # Every process in the namespaces (what a run started there), then the
  # namespaces: deleting one deletes its veth end, the peer and its iptables
  # rules.
  local ns pid
  for ns in $(all_ns); do
    for pid in $(ip netns pids "$ns" 2>/dev/null); do kill -TERM "$pid" 2>/dev/null; done
  done
  for pid in "${stamper_pids[@]}"; do kill -TERM "$pid" 2>/dev/null; done
  local i
  for i in $(seq 1 30); do
    local left=0
    for ns in $(all_ns); do [[ -n $(ip netns pids "$ns" 2>/dev/null) ]] && left=1; done
    [[ $left -eq 0 ]] && break
    sleep 0.1
  done
  for ns in $(all_ns); do
    for pid in $(ip netns pids "$ns" 2>/dev/null); do kill -KILL "$pid" 2>/dev/null; done
  done
  for pid in "${stamper_pids[@]}"; do kill -KILL "$pid" 2>/dev/null; wait "$pid" 2>/dev/null; done
  stamper_pids=()
  for ns in $(all_ns); do ip netns del "$ns" 2>/dev/null; done
  hosts=() addrs=()
}
on_exit() {
  teardown
  local left
  left=$(ip netns list | grep -o "^${tag}_[a-z0-9]*" || true)
  [[ -z $left ]] || echo "bench-discovery: namespaces left behind: $left" >&2
}
trap on_exit EXIT
trap 'echo "bench-discovery: interrupted" >&2; exit 130' INT TERM

# accounting_rules DOMAIN MAXID: an iptables-restore input that counts each
# datagram a host sends to its link by destination port: discovery (spdp: to
# the SPDP multicast port; meta: to a participant's unicast metatraffic
# port; server: to the Discovery Server), user data, or other (every rule
# returns, so each is counted once).
accounting_rules() {
  local maxid=$2 base=$((7400 + 250 * $1)) k
  echo "*filter"
  echo ":BD_ACCT - [0:0]"
  echo "-A OUTPUT -o eth0 -j BD_ACCT"
  echo "-A BD_ACCT -p udp --dport $base -m comment --comment spdp -j RETURN"
  echo "-A BD_ACCT -p udp --dport $ds_port -m comment --comment server -j RETURN"
  echo "-A BD_ACCT -p udp --dport $((base + 1)) -m comment --comment user -j RETURN"
  for ((k = 0; k <= maxid; k++)); do
    echo "-A BD_ACCT -p udp --dport $((base + 10 + 2 * k)) -m comment --comment meta -j RETURN"
    echo "-A BD_ACCT -p udp --dport $((base + 11 + 2 * k)) -m comment --comment user -j RETURN"
  done
  echo "-A BD_ACCT -m comment --comment other -j RETURN"
  echo "COMMIT"
}

# net_up MODE DOMAIN MAXID: the switch and the hosts of one run.
net_up() {
  local mode=$1 domain=$2 maxid=$3 k
  hosts=() addrs=()
  if [[ $mode == ds ]]; then hosts[1]=${tag}_ds addrs[1]=$subnet.1; fi
  for ((k = 1; k <= twin_hosts; k++)); do
    hosts[k + 1]=${tag}_t$k addrs[k + 1]=$subnet.$((k + 1))
  done
  hosts[9]=${tag}_obs addrs[9]=$subnet.9
  ip netns add "$ns_switch" &&
    ip -n "$ns_switch" link add br0 type bridge mcast_snooping 0 &&
    ip -n "$ns_switch" link set br0 up || return 1
  local ns
  for k in "${!hosts[@]}"; do
    ns=${hosts[k]}
    ip netns add "$ns" &&
      ip netns exec "$ns" sysctl -qw net.ipv6.conf.all.disable_ipv6=1 net.ipv6.conf.default.disable_ipv6=1 &&
      ip link add "${tag}v$k" netns "$ns" type veth peer name "p$k" netns "$ns_switch" &&
      ip -n "$ns" link set "${tag}v$k" name eth0 &&
      ip -n "$ns" addr add "${addrs[k]}/24" dev eth0 &&
      ip -n "$ns" link set lo up || return 1
    if [[ $mode == ds ]]; then
      # Linux sends to a multicast group through an interface whatever its
      # MULTICAST flag, so the hosts also drop it, both ways.
      ip -n "$ns" link set eth0 multicast off &&
        ip netns exec "$ns" iptables -A OUTPUT -o eth0 -d 224.0.0.0/4 -j DROP &&
        ip netns exec "$ns" iptables -A INPUT -i eth0 -d 224.0.0.0/4 -j DROP &&
        ip -n "$ns_switch" link set "p$k" multicast off || return 1
    else
      ip -n "$ns" link set eth0 multicast on || return 1
    fi
    # After the DROPs: what is dropped never reaches the link.
    accounting_rules "$domain" "$maxid" | ip netns exec "$ns" iptables-restore --noflush &&
      ip -n "$ns" link set eth0 up &&
      ip -n "$ns_switch" link set "p$k" master br0 &&
      ip -n "$ns_switch" link set "p$k" up || return 1
    if [[ $mode == multicast ]]; then ip -n "$ns" route add 224.0.0.0/4 dev eth0 || return 1; fi
  done
}

# snapshot NAME DIR: every switch port's counters and every host's iptables
# counters, each set with the time it was read (a loaded machine can delay
# one reader by seconds): the links all at once (shell builtins), each
# host's counters between two clock readings (their midpoint is its time).
snapshot() {
  local name=$1 dir=$2 k readers=()
  for k in "${!hosts[@]}"; do
    ip netns exec "${hosts[k]}" sh -c 'date +%s.%N; iptables-save -c -t filter; date +%s.%N' >"$dir/.acct_$k" &
    readers+=($!)
  done
  {
    echo "time $EPOCHREALTIME"
    # shellcheck disable=SC2016
    ip netns exec "$ns_switch" sh -c 'now=$(date +%s.%N); for k; do
        cd /sys/class/net/p$k/statistics && read a <rx_packets && read b <rx_bytes && read c <tx_packets &&
        read d <tx_bytes && echo link $k $a $b $c $d; done; echo link_time $now' sh "${!hosts[@]}"
    wait "${readers[@]}"
    for k in "${!hosts[@]}"; do
      echo "acct_time $k $(sed -n '1p;$p' "$dir/.acct_$k" | tr '\n' ' ')"
      grep -- '-A BD_ACCT' "$dir/.acct_$k" | sed "s/^/acct $k /"
    done
    echo "time_end $EPOCHREALTIME"
  } >"$dir/snap_$name.txt"
  rm -f "$dir"/.acct_*
}

# stamp N MARKER [SNAPSHOT DIR]: prefixes each line read with the wall-clock
# time it arrived. Once the lines have named N distinct twins (status lines of
# twin_service) it takes that snapshot at once, if named, then writes the
# time of that line to MARKER.
stamp() {
  local n=$1 marker=$2 snap=${3:-} snap_dir=${4:-} line t id service complete=0
  local -A seen=()
  while IFS= read -r line; do
    t=$EPOCHREALTIME
    printf '%s %s\n' "$t" "$line"
    if [[ $complete -eq 0 && $line == "status "* ]]; then
      read -r _ id service _ <<<"$line"
      [[ $service == twin_service ]] && seen[$id]=1
      if [[ ${#seen[@]} -ge $n ]]; then
        complete=1
        [[ -n $snap ]] && snapshot "$snap" "$snap_dir"
        echo "$t" >"$marker"
      fi
    fi
  done
}

# start_observer NS FILE N [SNAPSHOT DIR] -- ENV...: a twinctl watch on every
# twin, its lines stamped into FILE, FILE.all once it has heard N twins.
start_observer() {
  local ns=$1 file=$2 n=$3 snap=()
  shift 3
  while [[ $1 != -- ]]; do snap+=("$1"); shift; done
  shift
  rm -f "$file.all"
  ip netns exec "$ns" env "$@" nice -n 10 "$bin/twinctl" watch --domain "$domain" --timeout 3600 2>"$file.err" |
    stamp "$n" "$file.all" "${snap[@]}" >"$file" &
  stamper_pids+=($!)
}

# await_all FILE SINCE TIMEOUT: waits until FILE.all is written (start_observer)
# or TIMEOUT s have passed since SINCE; prints the time in it.
await_all() {
  while [[ ! -s $1.all ]]; do
    awk -v s="$2" -v now="$EPOCHREALTIME" -v to="$3" 'BEGIN { exit !(now - s > to) }' && return 1
    sleep 0.1
  done
  cat "$1.all"
}

# one_run MODE N DOMAIN DIR
one_run() {
  local mode=$1 n=$2 domain=$3 dir=$4 k i
  mkdir -p "$dir"
  local per_host=$(((n + twin_hosts - 1) / twin_hosts))
  net_up "$mode" "$domain" $((per_host + 10)) 2>"$dir/netns.err" || {
    echo "bench-discovery: cannot build the network: $(tail -n 1 "$dir/netns.err")" >&2
    return 2
  }
  local envs=(-u FASTRTPS_DEFAULT_PROFILES_FILE ARMTWIN_TRANSPORT=udp)
  [[ $mode == ds ]] && envs+=("ROS_DISCOVERY_SERVER=$subnet.1:$ds_port")
  snapshot start "$dir"
  if [[ $mode == ds ]]; then
    ip netns exec "${hosts[1]}" nice -n 10 fast-discovery-server -i 0 -l "$subnet.1" -p $ds_port \
      >"$dir/ds.log" 2>&1 &
    sleep 1
  fi
  start_observer "${hosts[9]}" "$dir/observer.txt" "$n" discovered "$dir" -- "${envs[@]}"
  sleep 3
  snapshot launch "$dir"
  local t_first=$EPOCHREALTIME
  for ((i = 0; i < n; i++)); do
    k=$((2 + i % twin_hosts))
    ip netns exec "${hosts[k]}" env "${envs[@]}" nice -n 10 "$bin/twin_service" --twin "arm$i" --domain "$domain" \
      >"$dir/twin_arm$i.log" 2>&1 &
  done
  local t_last=$EPOCHREALTIME
  local t_all
  if ! t_all=$(await_all "$dir/observer.txt" "$t_last" "$discover_timeout"); then
    echo "bench-discovery: $mode N=$n: the observer heard $(awk '$2 == "status" {print $3}' "$dir/observer.txt" |
      sort -u | wc -l) of $n twins within $discover_timeout s" >&2
    echo "t_first $t_first" >"$dir/times.txt"
    echo "t_last $t_last" >>"$dir/times.txt"
    teardown
    return 1
  fi
  sleep "$settle"
  snapshot settled "$dir"
  sleep "$steady"
  snapshot steady "$dir"
  # The newcomer: a second observer in a settled domain.
  local t_new=$EPOCHREALTIME t_new_all=""
  start_observer "${hosts[9]}" "$dir/newcomer.txt" "$n" -- "${envs[@]}"
  t_new_all=$(await_all "$dir/newcomer.txt" "$t_new" 60) || t_new_all=""
  {
    echo "t_first $t_first"
    echo "t_last $t_last"
    echo "t_all $t_all"
    echo "t_new $t_new"
    echo "t_new_all $t_new_all"
  } >"$dir/times.txt"
  grep -h -o "QoS profiles .*" "$dir/twin_arm0.log" | head -n 1 >"$dir/qos_in_use.txt"
  cat "$dir"/twin_arm*.log "$dir"/*.err 2>/dev/null | grep -i -E "warn|error" >"$dir/warnings.txt"
  teardown
  return 0
}

# --- the runs ----------------------------------------------------------------
echo "bench-discovery: modes [$modes], N [$participants], $repeats repeats, twins on $twin_hosts host(s)," \
  "settle $settle s, steady $steady s; binaries $bin"
echo "  load before: $(cut -d' ' -f1-3 /proc/loadavg) on $(nproc) cores"
failures=0 c=0
for mode in $modes; do
  for n in $participants; do
    domain=$((200 + c))
    c=$((c + 1))
    for ((r = 1; r <= repeats; r++)); do
      dir=$out/runs/$mode-$n-r$r
      printf '  %-9s N=%-3s run %d (domain %d) ... ' "$mode" "$n" "$r" "$domain"
      one_run "$mode" "$n" "$domain" "$dir"
      rc=$?
      [[ $rc -eq 2 ]] && exit 1
      [[ $rc -ne 0 ]] && failures=$((failures + 1))
      echo "{\"mode\": \"$mode\", \"n\": $n, \"repeat\": $r, \"domain\": $domain, \"twin_hosts\": $twin_hosts," \
        "\"settle_s\": $settle, \"steady_s\": $steady, \"load\": \"$(cut -d' ' -f1-3 /proc/loadavg)\"}" >"$dir/run.json"
      awk '$1 == "t_last" {l = $2} $1 == "t_all" {a = $2} $1 == "t_new" {n0 = $2} $1 == "t_new_all" {n1 = $2}
        END { if (a) printf "all %d discovered in %.2f s", '"$n"', a - l; else printf "FAILED";
              if (n1) printf ", newcomer %.2f s", n1 - n0; print "" }' "$dir/times.txt"
    done
  done
done
echo "  load after: $(cut -d' ' -f1-3 /proc/loadavg)"

# --- the figures --------------------------------------------------------------
if ! /usr/bin/python3 - "$out" <<'PY'
import json, statistics, sys
from pathlib import Path

out = Path(sys.argv[1])
KINDS = ("spdp", "meta", "server", "user", "other")
DISCOVERY = ("spdp", "meta", "server")


def read_snap(path):
    snap = {"links": {}, "acct": {}, "acct_time": {}, "acct_span": {}}
    for line in path.read_text().splitlines():
        f = line.split()
        if f[0] in ("time", "time_end", "link_time"):
            snap[f[0]] = float(f[1])
        elif f[0] == "link":
            snap["links"][int(f[1])] = dict(zip(("rx_packets", "rx_bytes", "tx_packets", "tx_bytes"), map(int, f[2:6])))
        elif f[0] == "acct_time":  # acct_time K BEFORE AFTER
            t0, t1 = float(f[2]), float(f[3])
            snap["acct_time"][int(f[1])], snap["acct_span"][int(f[1])] = (t0 + t1) / 2, t1 - t0
        elif f[0] == "acct":  # acct K [pkts:bytes] -A BD_ACCT ... --comment KIND -j RETURN
            pkts, byts = map(int, f[2].strip("[]").split(":"))
            counts = snap["acct"].setdefault(int(f[1]), {k: [0, 0] for k in KINDS})
            kind = f[f.index("--comment") + 1]
            counts[kind][0] += pkts
            counts[kind][1] += byts
    return snap


def role(k):
    return {1: "ds", 9: "observer"}.get(k, f"twins{k - 1}")


LINK_KEYS = ("sent_packets", "sent_bytes", "received_packets", "received_bytes")


def delta(a, b):
    """Traffic between two snapshots, per host and in all. The links' figures
    are over `seconds`, each host's iptables figures over its `acct_seconds`."""
    d = {"seconds": b["link_time"] - a["link_time"], "hosts": {}}
    for k, lb in b["links"].items():
        la = a["links"][k]
        h = {"sent_packets": lb["rx_packets"] - la["rx_packets"], "sent_bytes": lb["rx_bytes"] - la["rx_bytes"],
             "received_packets": lb["tx_packets"] - la["tx_packets"], "received_bytes": lb["tx_bytes"] - la["tx_bytes"],
             "acct_seconds": b["acct_time"][k] - a["acct_time"][k]}
        for kind in KINDS:
            (p1, b1), (p0, b0) = b["acct"][k][kind], a["acct"][k][kind]
            h[f"{kind}_datagrams"], h[f"{kind}_bytes"] = p1 - p0, b1 - b0
        for unit in ("datagrams", "bytes"):
            h[f"discovery_{unit}"] = sum(h[f"{kind}_{unit}"] for kind in DISCOVERY)
        d["hosts"][role(k)] = h
    for key in next(iter(d["hosts"].values())):
        if key != "acct_seconds":
            d[key] = sum(h[key] for h in d["hosts"].values())
    return d


def host_seconds(d, h, key):
    return d["seconds"] if key in LINK_KEYS else d["hosts"][h]["acct_seconds"]


def host_rates(d):
    return {h: {key + "_per_s": v / host_seconds(d, h, key) for key, v in hv.items() if key != "acct_seconds"}
            for h, hv in d["hosts"].items()}


def total(per_host):
    return {key: sum(h[key] for h in per_host.values()) for key in next(iter(per_host.values()))}


def excess(startup, steady):
    """The start-up's traffic beyond what the steady rate would have sent in
    the same time, per host and in all: what discovery cost once."""
    rates = host_rates(steady)
    per_host = {h: {key: v - rates[h][key + "_per_s"] * host_seconds(startup, h, key)
                    for key, v in hv.items() if key != "acct_seconds"}
                for h, hv in startup["hosts"].items()}
    return total(per_host), per_host


runs = []
for rdir in sorted((out / "runs").iterdir()):
    run = json.loads((rdir / "run.json").read_text())
    times = {}
    for line in (rdir / "times.txt").read_text().splitlines():
        f = line.split()
        times[f[0]] = float(f[1]) if len(f) > 1 else None
    run["launch_spread_s"] = times["t_last"] - times["t_first"]
    run["discover_s"] = times["t_all"] - times["t_last"] if times.get("t_all") else None
    run["newcomer_s"] = times["t_new_all"] - times["t_new"] if times.get("t_new_all") else None
    for name in ("qos_in_use", "warnings"):
        f = rdir / f"{name}.txt"
        run[name] = f.read_text().strip() if f.exists() else None
    snaps = {p.stem[5:]: read_snap(p) for p in rdir.glob("snap_*.txt")}
    run["snapshot_s"] = {name: s["time_end"] - s["time"] for name, s in snaps.items()}
    run["iptables_read_s_max"] = max(v for s in snaps.values() for v in s["acct_span"].values())
    if run["discover_s"] is not None:
        run["discovered_snapshot_lag_s"] = snaps["discovered"]["link_time"] - times["t_all"]
        run["before_twins"] = delta(snaps["start"], snaps["launch"])
        run["to_discovered"] = delta(snaps["launch"], snaps["discovered"])
        run["startup"] = delta(snaps["launch"], snaps["settled"])
        run["steady"] = delta(snaps["settled"], snaps["steady"])
        run["steady_rate_hosts"] = host_rates(run["steady"])
        run["steady_rate"] = total(run["steady_rate_hosts"])
        run["startup_excess"], run["startup_excess_hosts"] = excess(run["startup"], run["steady"])
    runs.append(run)


def stats(values):
    v = [x for x in values if x is not None]
    return {"median": statistics.median(v), "min": min(v), "max": max(v), "runs": len(v)} if v else None


FIGURES = {
    "discover_s": lambda r: r["discover_s"],
    "newcomer_s": lambda r: r["newcomer_s"],
    "to_discovered_packets": lambda r: r["to_discovered"]["sent_packets"],
    "to_discovered_bytes": lambda r: r["to_discovered"]["sent_bytes"],
    "startup_excess_packets": lambda r: r["startup_excess"]["sent_packets"],
    "startup_excess_bytes": lambda r: r["startup_excess"]["sent_bytes"],
    "startup_excess_discovery_bytes": lambda r: r["startup_excess"]["discovery_bytes"],
    "steady_packets_per_s": lambda r: r["steady_rate"]["sent_packets_per_s"],
    "steady_bytes_per_s": lambda r: r["steady_rate"]["sent_bytes_per_s"],
    "steady_discovery_bytes_per_s": lambda r: r["steady_rate"]["discovery_bytes_per_s"],
    "steady_user_bytes_per_s": lambda r: r["steady_rate"]["user_bytes_per_s"],
    "steady_delivered_bytes_per_s": lambda r: r["steady_rate"]["received_bytes_per_s"],
    "steady_busiest_link_bytes_per_s": lambda r: max(h["sent_bytes_per_s"] + h["received_bytes_per_s"]
                                                     for h in r["steady_rate_hosts"].values()),
}
configs = []
for key in sorted({(r["mode"], r["n"]) for r in runs}, key=lambda k: (k[1], k[0] != "multicast")):
    rs = [r for r in runs if (r["mode"], r["n"]) == key]
    ok = [r for r in rs if r["discover_s"] is not None]
    c = {"mode": key[0], "n": key[1], "runs": len(rs), "failed": len(rs) - len(ok)}
    c.update({name: stats([f(r) for r in ok]) for name, f in FIGURES.items()})
    configs.append(c)
(out / "results.json").write_text(json.dumps({"configs": configs, "runs": runs}, indent=1) + "\n")


def fmt(s, digits=0, scale=1.0):
    """median [min–max], the range left out when it rounds to one value."""
    if s is None:
        return "—"
    m, lo, hi = (f"{s[k] / scale:,.{digits}f}" for k in ("median", "min", "max"))
    return m if lo == hi else f"{m} [{lo}–{hi}]"


name = {"multicast": "multicast", "ds": "Discovery Server"}
failed = lambda c: f" ({c['failed']} of {c['runs']} runs failed)" if c["failed"] else ""
time_table = ["| discovery | N | the observer hears all N | a newcomer hears all N | load average (1 min) at the runs' ends |",
              "|---|---|---|---|---|"]
traffic_table = [
    "| discovery | N | start until all heard: packets, kB | start-up excess: kB (discovery) "
    "| steady: packets/s | steady: kB/s (discovery) | steady: kB/s on the busiest link |",
    "|---|---|---|---|---|---|---|"]
for c in configs:
    loads = sorted(float(r["load"].split()[0]) for r in runs if (r["mode"], r["n"]) == (c["mode"], c["n"]))
    time_table.append(f"| {name[c['mode']]} | {c['n']} | {fmt(c['discover_s'], 2)} s | {fmt(c['newcomer_s'], 2)} s "
                      f"| {loads[0]:.1f}–{loads[-1]:.1f} |" + failed(c))
    traffic_table.append(
        f"| {name[c['mode']]} | {c['n']} | {fmt(c['to_discovered_packets'])}, {fmt(c['to_discovered_bytes'], 0, 1e3)} "
        f"| {fmt(c['startup_excess_bytes'], 0, 1e3)} ({fmt(c['startup_excess_discovery_bytes'], 0, 1e3)}) "
        f"| {fmt(c['steady_packets_per_s'], 0)} | {fmt(c['steady_bytes_per_s'], 1, 1e3)} "
        f"({fmt(c['steady_discovery_bytes_per_s'], 1, 1e3)}) | {fmt(c['steady_busiest_link_bytes_per_s'], 1, 1e3)} |"
        + failed(c))
table = "\n".join(time_table) + "\n\n" + "\n".join(traffic_table)
(out / "table.md").write_text(table + "\n")
print()
print(table)
print(f"\nmedian [range] of the runs; raw figures in {out / 'results.json'}")
PY
then
  failures=$((failures + 1))
fi

trap - EXIT
on_exit
left=$(ip netns list | grep -c "^${tag}_" || true)
echo "namespaces of this run left: $left"
[[ $failures -eq 0 ]] || { echo "bench-discovery: $failures failure(s)"; exit 1; }
