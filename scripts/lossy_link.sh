# shellcheck shell=bash
# A lossy link between two "hosts", sourced by tests/scripts/loss_test.sh and
# scripts/bench-loss.sh: two network namespaces joined by one veth pair,
#   ${LINK_TAG}_twin   10.233.0.1  eth0   (the twins)
#   ${LINK_TAG}_agent  10.233.0.2  eth0   (the clients)
# multicast routed to the link (Fast DDS's default discovery), IPv6 off, and
# random loss on what each host receives from the link, both ways:
#   INPUT -i eth0 -j ARMTWIN_LOSS
#   ARMTWIN_LOSS: -m statistic --mode random --probability P -j DROP
# Every datagram crosses one INPUT, so each direction loses a fraction P of
# its datagrams, discovery and user data alike. Run DDS on UDPv4 only
# (ARMTWIN_TRANSPORT=udp): shared memory would bypass the link.
#
# Set LINK_TAG (unique to the run: include $$) before calling:
#   link_sweep PREFIX   removes the namespaces a killed run of PREFIX<pid>_ left
#   link_up             builds the link (non-zero, with the error on stderr,
#                       if this machine cannot: no root, no netns, no netfilter)
#   link_loss P         sets the loss to P (0 removes the DROP rule) and zeroes
#                       the counters
#   link_counts         prints "RECEIVED DROPPED": the datagrams both hosts
#                       received from the link since link_loss, and those
#                       dropped
#   link_exec twin|agent CMD...   CMD in that host, UDP only (exec: $! of a
#                       background link_exec ... & is the shell's, so start
#                       background services with "ip netns exec" directly)
#   link_stop           stops every process in either host (TERM, then KILL)
#   link_down           link_stop, then deletes both namespaces (their veth
#                       ends and iptables rules go with them)
#   link_left           prints what of the link is left (namespaces, links),
#                       nothing when all is gone

LINK_SUBNET=10.233.0

link_ns() { echo "${LINK_TAG}_$1"; }

link_sweep() {
  local prefix=$1 ns pid owner
  for ns in $(ip netns list 2>/dev/null | awk '{print $1}' | grep -E "^${prefix}[0-9]+_(twin|agent)$"); do
    owner=${ns#"$prefix"}
    owner=${owner%%_*}
    kill -0 "$owner" 2>/dev/null && continue
    for pid in $(ip netns pids "$ns" 2>/dev/null); do kill -KILL "$pid" 2>/dev/null; done
    ip netns del "$ns" 2>/dev/null
  done
}

link_up() {
  local twin agent
  twin=$(link_ns twin) agent=$(link_ns agent)
  ip netns add "$twin" && ip netns add "$agent" &&
    ip link add "${LINK_TAG}t" netns "$twin" type veth peer name "${LINK_TAG}a" netns "$agent" || return 1
  local ns dev i=1
  for ns in "$twin" "$agent"; do
    dev=${LINK_TAG}t
    [[ $ns == "$agent" ]] && dev=${LINK_TAG}a
    ip netns exec "$ns" sysctl -qw net.ipv6.conf.all.disable_ipv6=1 net.ipv6.conf.default.disable_ipv6=1 &&
      ip -n "$ns" link set "$dev" name eth0 &&
      ip -n "$ns" addr add "$LINK_SUBNET.$i/24" dev eth0 &&
      ip -n "$ns" link set eth0 up &&
      ip -n "$ns" link set lo up &&
      ip -n "$ns" route add 224.0.0.0/4 dev eth0 &&
      ip netns exec "$ns" iptables -w -N ARMTWIN_LOSS &&
      ip netns exec "$ns" iptables -w -A INPUT -i eth0 -j ARMTWIN_LOSS || return 1
    i=$((i + 1))
  done
}

link_loss() {
  local p=$1 ns
  for ns in "$(link_ns twin)" "$(link_ns agent)"; do
    ip netns exec "$ns" iptables -w -F ARMTWIN_LOSS || return 1
    if [[ $p != 0 ]]; then
      ip netns exec "$ns" iptables -w -A ARMTWIN_LOSS -m statistic --mode random --probability "$p" -j DROP ||
        return 1
    fi
    ip netns exec "$ns" iptables -w -Z INPUT && ip netns exec "$ns" iptables -w -Z ARMTWIN_LOSS || return 1
  done
}

link_counts() {
  local ns received=0 dropped=0 n
  for ns in "$(link_ns twin)" "$(link_ns agent)"; do
    n=$(ip netns exec "$ns" iptables -w -nvxL INPUT | awk '$3 == "ARMTWIN_LOSS" {s += $1} END {print s + 0}')
    received=$((received + n))
    n=$(ip netns exec "$ns" iptables -w -nvxL ARMTWIN_LOSS | awk '$3 == "DROP" {s += $1} END {print s + 0}')
    dropped=$((dropped + n))
  done
  echo "$received $dropped"
}

link_exec() {
  local ns
  ns=$(link_ns "$1")
  shift
  ip netns exec "$ns" env ARMTWIN_TRANSPORT=udp "$@"
}

link_stop() {
  local ns pid i left
  for ns in "$(link_ns twin)" "$(link_ns agent)"; do
    for pid in $(ip netns pids "$ns" 2>/dev/null); do kill -TERM "$pid" 2>/dev/null; done
  done
  for i in $(seq 1 30); do
    left=$(ip netns pids "$(link_ns twin)" 2>/dev/null; ip netns pids "$(link_ns agent)" 2>/dev/null)
    [[ -z $left ]] && break
    sleep 0.1
  done
  for ns in "$(link_ns twin)" "$(link_ns agent)"; do
    for pid in $(ip netns pids "$ns" 2>/dev/null); do kill -KILL "$pid" 2>/dev/null; done
  done
}

link_down() {
  link_stop
  ip netns del "$(link_ns twin)" 2>/dev/null
  ip netns del "$(link_ns agent)" 2>/dev/null
}

link_left() {
  ip netns list 2>/dev/null | awk '{print $1}' | grep -E "^${LINK_TAG}_(twin|agent)$"
  ip -o link show 2>/dev/null | grep -E "${LINK_TAG}[ta][@:]" | awk -F': ' '{print "link " $2}'
}
