"""Network namespaces: "hosts" on one machine, for DDS across a network.

Every namespace of one network is named TAG_NAME: TAG is unique to the run
that made it (a short prefix and the run's pid, e.g. at4711), NAME the
host's. Each host reaches the network through a veth pair whose end in it
is renamed eth0. Two layouts:

  star    hosts NAME:K, each at SUBNET.K, its veth peer port pK of the bridge
          br0 in a switch namespace TAG_SWITCH (tests/scripts/netns_test.sh,
          scripts/bench-discovery.sh); multicast on, or off and dropped
          (iptables) both ways on every host's link;
  link    two hosts, TAG_twin at 10.233.0.1 and TAG_agent at 10.233.0.2, on
          one veth pair, each dropping a random fraction P of the datagrams
          it receives from the link (the ARMTWIN_LOSS chain, set by loss())
          (scripts/lossy_link.sh).

Whatever made them, stop() ends every process in TAG_* (SIGTERM, then
SIGKILL after a grace period) and down() does that and deletes the
namespaces, their veth ends and iptables rules with them.

    python3 -m armtwin_tools.netns star TAG --subnet A.B.C [--switch NAME] [--no-snooping]
                                        [--multicast on|off] [--no-ipv6] [--multicast-route] NAME:K...
    python3 -m armtwin_tools.netns link TAG
    python3 -m armtwin_tools.netns loss TAG P         the link's loss (0: none); zeroes its counters
    python3 -m armtwin_tools.netns counts TAG         "RECEIVED DROPPED": the link's datagrams since loss
    python3 -m armtwin_tools.netns stop TAG [--grace S]
    python3 -m armtwin_tools.netns down TAG [--grace S]
    python3 -m armtwin_tools.netns left TAG           what of TAG is left (namespaces, "link NAME")
    python3 -m armtwin_tools.netns sweep PREFIX       removes what killed runs PREFIX<pid>_ left

star and link exit 1, with the failing command's error last on stderr,
where this machine cannot make them (no root, no netns, no veth, no
netfilter); what they made so far is left for down().
"""

import argparse
import os
import re
import signal
import subprocess
import sys

from . import procs

LINK_SUBNET = "10.233.0"
LINK_HOSTS = ("twin", "agent")
LOSS_CHAIN = "ARMTWIN_LOSS"
MULTICAST = "224.0.0.0/4"


class SetupError(Exception):
    """A command building a network failed (its own error went to stderr)."""


def _run(argv, err=None, input=None):
    if subprocess.run(argv, stderr=err, input=input, text=True).returncode != 0:
        raise SetupError(" ".join(argv))


def command(ns, argv, env=()):
    """The argv running `argv` in namespace `ns`, with the environment
    changes `env` (env(1) arguments: NAME=VALUE, -u NAME). ip netns exec
    execs it: the pid of a Popen of this is the program's own."""
    return ["ip", "netns", "exec", ns] + (["env", *env] if env else []) + [str(a) for a in argv]


def _configure(ns, dev, address, *, ipv6=True, multicast=None, rules=None, route=False, switch=None, port=None,
               err=None):
    """One host: its veth end `dev` (already in `ns`) becomes eth0 at
    `address`/24, up with lo; multicast "off" drops multicast both ways on
    the link (Linux sends to a group through an interface whatever its
    MULTICAST flag, hence the iptables rules too), "on" sets the flag;
    `rules`, an iptables-restore input, is added after those DROPs (what they
    drop never reaches it); `route` routes multicast to the link; `port`, the
    veth peer in `switch`, is plugged into its bridge."""
    ipn = ["ip", "-n", ns]
    if not ipv6:
        _run(command(ns, ["sysctl", "-qw", "net.ipv6.conf.all.disable_ipv6=1",
                          "net.ipv6.conf.default.disable_ipv6=1"]), err)
    _run(ipn + ["link", "set", dev, "name", "eth0"], err)
    _run(ipn + ["addr", "add", f"{address}/24", "dev", "eth0"], err)
    _run(ipn + ["link", "set", "lo", "up"], err)
    if multicast == "off":
        _run(ipn + ["link", "set", "eth0", "multicast", "off"], err)
        _run(command(ns, ["iptables", "-w", "-A", "OUTPUT", "-o", "eth0", "-d", MULTICAST, "-j", "DROP"]), err)
        _run(command(ns, ["iptables", "-w", "-A", "INPUT", "-i", "eth0", "-d", MULTICAST, "-j", "DROP"]), err)
        if port:
            _run(["ip", "-n", switch, "link", "set", port, "multicast", "off"], err)
    elif multicast == "on":
        _run(ipn + ["link", "set", "eth0", "multicast", "on"], err)
    if rules:
        _run(command(ns, ["iptables-restore", "--noflush"]), err, input=rules)
    _run(ipn + ["link", "set", "eth0", "up"], err)
    if port:
        _run(["ip", "-n", switch, "link", "set", port, "master", "br0"], err)
        _run(["ip", "-n", switch, "link", "set", port, "up"], err)
    if route:
        _run(ipn + ["route", "add", MULTICAST, "dev", "eth0"], err)


def star(tag, subnet, hosts, *, switch="switch", snooping=True, multicast=None, ipv6=True, route=False, rules=None,
         err=None):
    """Builds a switched network: namespace TAG_SWITCH holding the bridge br0
    (multicast snooping off with snooping=False: it floods multicast to every
    port), and for each K, NAME of `hosts` the namespace TAG_NAME at
    SUBNET.K, linked by a veth pair (TAGvK, renamed eth0, and port pK). For
    multicast, route and ipv6=False see _configure(); `rules(K)`, if given,
    is host K's iptables-restore input. Returns {K: namespace}; raises
    SetupError when a step fails."""
    sw = f"{tag}_{switch}"
    _run(["ip", "netns", "add", sw], err)
    _run(["ip", "-n", sw, "link", "add", "br0", "type", "bridge"] + ([] if snooping else ["mcast_snooping", "0"]), err)
    _run(["ip", "-n", sw, "link", "set", "br0", "up"], err)
    made = {}
    for k in sorted(hosts):
        ns = made[k] = f"{tag}_{hosts[k]}"
        _run(["ip", "netns", "add", ns], err)
        _run(["ip", "link", "add", f"{tag}v{k}", "netns", ns, "type", "veth", "peer", "name", f"p{k}", "netns", sw], err)
        _configure(ns, f"{tag}v{k}", f"{subnet}.{k}", ipv6=ipv6, multicast=multicast, route=route,
                   rules=rules(k) if rules else None, switch=sw, port=f"p{k}", err=err)
    return made


def link_namespaces(tag):
    """The lossy link's two namespaces: TAG_twin, TAG_agent."""
    return [f"{tag}_{h}" for h in LINK_HOSTS]


def link(tag, err=None):
    """Builds the lossy link: TAG_twin (LINK_SUBNET.1) and TAG_agent (.2)
    joined by one veth pair (TAGt, TAGa), IPv6 off, multicast routed to the
    link, and every datagram either receives from it passed through the
    chain ARMTWIN_LOSS (empty until loss()). Raises SetupError when a step
    fails."""
    names = link_namespaces(tag)
    devs = [f"{tag}{h[0]}" for h in LINK_HOSTS]
    for ns in names:
        _run(["ip", "netns", "add", ns], err)
    _run(["ip", "link", "add", devs[0], "netns", names[0], "type", "veth", "peer", "name", devs[1], "netns", names[1]],
         err)
    chain = f"*filter\n:{LOSS_CHAIN} - [0:0]\n-A INPUT -i eth0 -j {LOSS_CHAIN}\nCOMMIT\n"
    for i, (ns, dev) in enumerate(zip(names, devs), 1):
        _configure(ns, dev, f"{LINK_SUBNET}.{i}", ipv6=False, rules=chain, route=True, err=err)


def loss(tag, p):
    """Sets the link's loss: each host drops a random fraction `p` (text, as
    iptables takes it; "0" removes the rule) of what it receives from the
    link, and its counters restart at zero. Raises SetupError on failure."""
    for ns in link_namespaces(tag):
        _run(command(ns, ["iptables", "-w", "-F", LOSS_CHAIN]))
        if p != "0":
            _run(command(ns, ["iptables", "-w", "-A", LOSS_CHAIN, "-m", "statistic", "--mode", "random",
                              "--probability", p, "-j", "DROP"]))
        _run(command(ns, ["iptables", "-w", "-Z", "INPUT"]))
        _run(command(ns, ["iptables", "-w", "-Z", LOSS_CHAIN]))


def _packets(ns, chain, target):
    """The packets counted by `chain`'s rules that jump to `target`."""
    out = subprocess.run(command(ns, ["iptables", "-w", "-nvxL", chain]), capture_output=True, text=True).stdout
    return sum(int(f[0]) for f in (line.split() for line in out.splitlines()) if len(f) > 2 and f[2] == target)


def counts(tag):
    """(received, dropped): the datagrams both hosts of the link received from
    it since loss(), and those they dropped."""
    received = dropped = 0
    for ns in link_namespaces(tag):
        received += _packets(ns, "INPUT", LOSS_CHAIN)
        dropped += _packets(ns, LOSS_CHAIN, "DROP")
    return received, dropped


def _all_namespaces():
    out = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout
    return [line.split()[0] for line in out.splitlines() if line.strip()]


def namespaces(tag):
    """The namespaces named TAG_*."""
    return [ns for ns in _all_namespaces() if ns.startswith(f"{tag}_")]


def _pids_in(ns):
    out = subprocess.run(["ip", "netns", "pids", ns], capture_output=True, text=True).stdout
    return [int(p) for p in out.split()]


def pids(tag):
    """Every process in a namespace TAG_*."""
    return [p for ns in namespaces(tag) for p in _pids_in(ns)]


def stop(tag, grace=3.0):
    """Stops every process in the namespaces TAG_* (what a run started there
    and anything those started): SIGTERM, then SIGKILL to what is left after
    `grace` s."""
    procs.terminate(lambda: pids(tag), grace)


def down(tag, grace=3.0):
    """stop(), then deletes the namespaces TAG_*: their veth ends (and the
    peers) and iptables rules go with them."""
    stop(tag, grace)
    for ns in namespaces(tag):
        subprocess.run(["ip", "netns", "del", ns], stderr=subprocess.DEVNULL)


def left(tag):
    """What of TAG is left: its namespaces' names, and "link NAME" for each
    veth end of it in this namespace."""
    out = subprocess.run(["ip", "-o", "link", "show"], capture_output=True, text=True).stdout
    ours = re.compile(rf"^{re.escape(tag)}[a-z]+[0-9]*(@|$)")
    links = [f.split(": ")[1] for f in out.splitlines() if len(f.split(": ")) > 1]
    return namespaces(tag) + [f"link {name}" for name in links if ours.match(name)]


def sweep(prefix):
    """Removes the namespaces PREFIX<pid>_NAME whose run (process <pid>) is
    gone, killed before it could remove them, with every process in them."""
    for ns in _all_namespaces():
        m = re.fullmatch(rf"{re.escape(prefix)}([0-9]+)_[a-z0-9]+", ns)
        if not m:
            continue
        try:
            os.kill(int(m.group(1)), 0)
            continue  # its run is still there
        except ProcessLookupError:
            pass
        except PermissionError:
            continue
        for pid in _pids_in(ns):
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        subprocess.run(["ip", "netns", "del", ns], stderr=subprocess.DEVNULL)


def _host(spec):
    name, _, k = spec.partition(":")
    if not re.fullmatch(r"[a-z0-9]+", name) or not k.isdigit():
        raise argparse.ArgumentTypeError(f"a host is NAME:K, not '{spec}'")
    return int(k), name


def main(argv=None):
    p = argparse.ArgumentParser(prog="armtwin_tools.netns", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("star", help="a bridge in TAG_SWITCH and the hosts TAG_NAME on it")
    s.add_argument("tag")
    s.add_argument("hosts", nargs="+", type=_host, metavar="NAME:K", help="host NAME at SUBNET.K on port pK")
    s.add_argument("--subnet", required=True, help="the hosts' /24, A.B.C")
    s.add_argument("--switch", default="switch", help="the switch namespace's NAME (default switch)")
    s.add_argument("--no-snooping", action="store_true", help="the bridge floods multicast to every port")
    s.add_argument("--multicast", choices=("on", "off"), help="off: dropped both ways on every link")
    s.add_argument("--no-ipv6", action="store_true")
    s.add_argument("--multicast-route", action="store_true", help="route 224.0.0.0/4 to the link")
    sub.add_parser("link", help="the lossy link TAG_twin -- TAG_agent").add_argument("tag")
    s = sub.add_parser("loss", help="the link's loss P (0: none); zeroes its counters")
    s.add_argument("tag")
    s.add_argument("p")
    sub.add_parser("counts", help="RECEIVED DROPPED since loss").add_argument("tag")
    for name, what in (("stop", "every process in TAG_*"), ("down", "stop, then delete TAG_*")):
        s = sub.add_parser(name, help=what)
        s.add_argument("tag")
        s.add_argument("--grace", type=float, default=3.0, help="seconds from SIGTERM to SIGKILL (default 3)")
    sub.add_parser("left", help="what of TAG is left").add_argument("tag")
    sub.add_parser("sweep", help="remove what killed runs PREFIX<pid>_ left").add_argument("prefix")
    a = p.parse_args(argv)
    try:
        if a.command == "star":
            star(a.tag, a.subnet, dict(a.hosts), switch=a.switch, snooping=not a.no_snooping, multicast=a.multicast,
                 ipv6=not a.no_ipv6, route=a.multicast_route)
        elif a.command == "link":
            link(a.tag)
        elif a.command == "loss":
            loss(a.tag, a.p)
        elif a.command == "counts":
            print(*counts(a.tag))
        elif a.command == "stop":
            stop(a.tag, a.grace)
        elif a.command == "down":
            down(a.tag, a.grace)
        elif a.command == "left":
            for line in left(a.tag):
                print(line)
        elif a.command == "sweep":
            sweep(a.prefix)
    except SetupError:
        return 1  # the failing command's error is on stderr, last
    return 0


if __name__ == "__main__":
    sys.exit(main())
