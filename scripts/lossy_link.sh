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
# The link itself is armtwin_tools.netns's (scripts/armtwin_tools/netns.py);
# these are its names in bash. It sources scripts/lib/procs.sh.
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

# shellcheck source-path=SCRIPTDIR source=lib/procs.sh
source "$(dirname "${BASH_SOURCE[0]}")/lib/procs.sh"

link_ns() { echo "${LINK_TAG}_$1"; }
link_sweep() { armtwin_tools netns sweep "$1"; }
link_up() { armtwin_tools netns link "$LINK_TAG"; }
link_loss() { armtwin_tools netns loss "$LINK_TAG" "$1"; }
link_counts() { armtwin_tools netns counts "$LINK_TAG"; }
link_stop() { armtwin_tools netns stop "$LINK_TAG"; }
link_down() { armtwin_tools netns down "$LINK_TAG"; }
link_left() { armtwin_tools netns left "$LINK_TAG"; }

link_exec() {
  local ns
  ns=$(link_ns "$1")
  shift
  ip netns exec "$ns" env ARMTWIN_TRANSPORT=udp "$@"
}
