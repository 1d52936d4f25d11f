"""Discovery Server or multicast: what discovery costs, in time and traffic.

For each N (--participants) and each discovery mode it builds a small
network of "hosts" (network namespaces, each with a veth pair to a bridge
in a switch namespace: armtwin_tools.netns.star, as tests/scripts/netns_test.sh's),
DDS on UDPv4 only (ARMTWIN_TRANSPORT=udp):
  ds        10.232.0.1   fast-discovery-server (Discovery Server mode only)
  twins1..H 10.232.0.2-  N idle lockstep twin_service processes (arm0..),
                         spread round-robin over H hosts (--twin-hosts, 2)
  observer  10.232.0.9   twinctl watch (one long-running observer), later a
                         second one (the newcomer)
  multicast: SIMPLE discovery, multicast on, every host routes 224.0.0.0/4
             to its link, the bridge floods multicast to every port (no
             snooping), no ROS_DISCOVERY_SERVER;
  ds:        multicast off and dropped (iptables) on every host's link,
             ROS_DISCOVERY_SERVER=10.232.0.1:11811 for every participant.
One run: start the server (ds), then the observer; 3 s later start the N
twins at once. Every process runs at nice 10. Figures:
  - discover_s: from the moment the last twin is started until the observer
    has received a status from every one of the N (the status topic is
    transient-local, so a twin's status arrives as soon as the observer's
    reader matches its writer: that is, once both have discovered each
    other, participants and endpoints). Includes the twins' own start-up.
  - newcomer_s: once settled, a second observer starts; the time until it
    has heard every twin.
    Not measured: the time until each twin has found every other. No twin
    reads a topic another writes, so a twin shows nothing for it (and with
    the server, twins are never told of each other).
  - traffic, from /sys/class/net/pK/statistics/{rx,tx}_{packets,bytes} of
    the veth ends in the switch namespace (pK's rx is what host K sent, its
    tx what host K received; frames as on the wire, IP fragments each
    counted), read before the twins start, at "all discovered", at the end
    of the start-up (--settle s after all discovered) and after a
    steady-state window (--steady s): so the start-up burst, the
    steady-state rate, and the start-up's excess over that rate (the
    one-off cost of discovery).
  - the same datagrams split by destination port with iptables counters on
    each host's OUTPUT to its link: discovery (metatraffic: SPDP multicast
    7400+250*D, unicast metatraffic 7410+250*D+2*id, the server's 11811)
    and user data (7401+250*D, 7411+250*D+2*id: the twins' status topic,
    once a second to each observer, and its reliability traffic). iptables
    counts datagrams before fragmentation, IP header included.
The executables load the QoS profiles they find themselves (next to the
binaries in ../share/armtwin/, else the source tree's services/qos/; the
run's log line is in results.json); FASTRTPS_DEFAULT_PROFILES_FILE is
unset for them.
Each configuration is run --repeats times in a fresh network; the table
has the median and the range. Every process, namespace, link and iptables
rule is gone afterwards, also on failure or Ctrl-C. DDS domains 200-209.

Usage: scripts/bench-discovery.sh [--bin DIR] [--out DIR]
         [--participants "8 32"] [--repeats 3] [--steady 30] [--settle 10]
         [--twin-hosts 2] [--modes "multicast ds"]
  --bin   the twin_service and twinctl to run (default build/bin)
  --out   where the raw figures go: results.json, table.md, logs (default
          runs/bench-discovery)
Needs root, iproute2 (ip netns), iptables and fast-discovery-server
(fastdds-tools); exits 77 without them.

scripts/bench-discovery.sh runs it: python3 -m armtwin_tools.discovery_bench [options].
"""

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
import traceback
from pathlib import Path

from . import netns, procs
from .tables import row, rule, stats, write_atomic, write_json

# The source tree (as the path this was imported by names it, like a shell's pwd).
ROOT = Path(os.path.abspath(__file__)).parents[2]
NAME = "bench-discovery"
SUBNET = "10.232.0"
DS_PORT = 11811
DISCOVER_TIMEOUT = 180  # s: a run that has not discovered all by then fails
NEWCOMER_TIMEOUT = 60
# The usage: from "Usage:" to the "Needs root" line, as --help prints it.
USAGE = re.search(r"^Usage:.*?^Needs root[^\n]*\n", __doc__, re.M | re.S).group(0)
OPTIONS = {"--bin": "bin", "--out": "out", "--participants": "participants", "--repeats": "repeats",
           "--steady": "steady", "--settle": "settle", "--twin-hosts": "twin_hosts", "--modes": "modes"}


class Interrupted(Exception):
    """SIGINT or SIGTERM."""


def fail(message):
    print(f"{NAME}: {message}", file=sys.stderr)
    sys.exit(1)


def epoch():
    """The wall-clock time as bash's EPOCHREALTIME writes it: s.microseconds."""
    ns = time.time_ns()
    return f"{ns // 10**9}.{ns // 1000 % 10**6:06d}"


def loadavg():
    return " ".join(Path("/proc/loadavg").read_text().split()[:3])


def last_line(path):
    lines = Path(path).read_text(errors="replace").splitlines()
    return lines[-1] if lines else ""


def accounting_rules(domain, maxid):
    """An iptables-restore input that counts each datagram a host sends to its
    link by destination port: discovery (spdp: to the SPDP multicast port;
    meta: to a participant's unicast metatraffic port; server: to the
    Discovery Server), user data, or other (every rule returns, so each is
    counted once)."""
    base = 7400 + 250 * domain
    lines = ["*filter", ":BD_ACCT - [0:0]", "-A OUTPUT -o eth0 -j BD_ACCT",
             f"-A BD_ACCT -p udp --dport {base} -m comment --comment spdp -j RETURN",
             f"-A BD_ACCT -p udp --dport {DS_PORT} -m comment --comment server -j RETURN",
             f"-A BD_ACCT -p udp --dport {base + 1} -m comment --comment user -j RETURN"]
    for k in range(maxid + 1):
        lines.append(f"-A BD_ACCT -p udp --dport {base + 10 + 2 * k} -m comment --comment meta -j RETURN")
        lines.append(f"-A BD_ACCT -p udp --dport {base + 11 + 2 * k} -m comment --comment user -j RETURN")
    lines += ["-A BD_ACCT -m comment --comment other -j RETURN", "COMMIT"]
    return "\n".join(lines) + "\n"


# Every switch port's counters, read at once by shell builtins (a loaded
# machine can delay one reader by seconds), with the time they were read.
LINKS = r"""now=$(date +%s.%N); for k; do
        cd /sys/class/net/p$k/statistics && read a <rx_packets && read b <rx_bytes && read c <tx_packets &&
        read d <tx_bytes && echo link $k $a $b $c $d; done; echo link_time $now"""
# A host's iptables counters between two clock readings (their midpoint is its time).
ACCOUNTS = "date +%s.%N; iptables-save -c -t filter; date +%s.%N"


class Observer:
    """A twinctl watch on every twin in namespace `ns`: its lines, each
    prefixed with the wall-clock time it arrived, in FILE (its stderr in
    FILE.err). Once the lines have named `n` distinct twins (status lines of
    twin_service) it takes the snapshot `snap` (NAME, DIR) at once, if
    given, then writes the time of that line to FILE.all."""

    def __init__(self, bench, ns, file, n, env, snap=None):
        self.bench, self.file, self.n, self.snap = bench, Path(file), n, snap
        self.marker = Path(f"{file}.all")
        self.marker.unlink(missing_ok=True)
        self.heard = threading.Event()
        with open(f"{file}.err", "w") as err:
            self.proc = bench.spawn(ns, ["nice", "-n", "10", bench.bin / "twinctl", "watch", "--domain",
                                         bench.domain, "--timeout", "3600"], env, stdout=subprocess.PIPE, stderr=err)
        self.thread = threading.Thread(target=self._stamp, daemon=True)
        self.thread.start()

    def _stamp(self):
        seen, complete = set(), False
        with open(self.file, "w") as out:
            for raw in self.proc.stdout:
                t = epoch()
                line = raw.decode(errors="replace").rstrip("\n")
                out.write(f"{t} {line}\n")
                out.flush()
                if not complete and line.startswith("status "):
                    fields = line.split()
                    if len(fields) > 2 and fields[2] == "twin_service":
                        seen.add(fields[1])
                    if len(seen) >= self.n:
                        complete = True
                        if self.snap:
                            self.bench.snapshot(*self.snap)
                        self.marker.write_text(t + "\n")
                        self.heard.set()

    def await_all(self, since, timeout):
        """The time the observer had heard all N (FILE.all), or None when it
        had not `timeout` s after `since` (an epoch() string)."""
        if not self.heard.wait(max(0.0, float(since) + timeout - time.time())):
            return None
        return self.marker.read_text().strip()

    def heard_count(self):
        """How many twins its status lines named."""
        lines = (line.split() for line in self.file.read_text(errors="replace").splitlines())
        return len({f[2] for f in lines if len(f) > 2 and f[1] == "status"})


class Bench:
    """One benchmark: its options, this run's network (namespaces bdPID_*)
    and the processes started in it."""

    def __init__(self, opts):
        # parse()'s options: bin, out, participants, modes, repeats, settle,
        # steady, twin_hosts, and some as given (*_text, for the output).
        vars(self).update(opts)
        self.tag = f"bd{os.getpid()}"
        self.hosts = {}  # host K: namespace; ports: 1 the server (ds only), 2.. the twins, 9 the observer
        self.children = []
        self.observers = []
        self.domain = None

    def spawn(self, ns, argv, env=(), **popen):
        """argv in namespace `ns`, in its own process group (Ctrl-C reaches
        this benchmark, which stops it), recorded to be reaped."""
        p = subprocess.Popen(netns.command(ns, argv, env), process_group=0, **popen)
        self.children.append(p)
        return p

    def net_up(self, mode, maxid, err):
        """The switch and the hosts of one run."""
        hosts = {1: "ds"} if mode == "ds" else {}
        hosts.update({k + 1: f"t{k}" for k in range(1, self.twin_hosts + 1)})
        hosts[9] = "obs"
        rules = accounting_rules(self.domain, maxid)
        self.hosts = netns.star(self.tag, SUBNET, hosts, switch="sw", snooping=False,
                                multicast="off" if mode == "ds" else "on", ipv6=False,
                                route=mode == "multicast", rules=lambda k: rules, err=err)

    def teardown(self):
        """Every process in the namespaces (what a run started there), then the
        namespaces: deleting one deletes its veth end, the peer and its
        iptables rules."""
        netns.stop(self.tag)
        for o in self.observers:
            o.thread.join(5)  # its twinctl is gone: its pipe ends
        procs.stop(self.children, grace=3.0)
        netns.down(self.tag)
        self.hosts, self.children, self.observers = {}, [], []

    def snapshot(self, name, rdir):
        """Every switch port's counters and every host's iptables counters
        into DIR/snap_NAME.txt, each set with the time it was read."""
        readers = {}
        for k, ns in sorted(self.hosts.items()):
            with open(rdir / f".acct_{k}", "w") as f:
                readers[k] = subprocess.Popen(netns.command(ns, ["sh", "-c", ACCOUNTS]), stdout=f)
        lines = [f"time {epoch()}\n"]
        lines.append(subprocess.run(netns.command(f"{self.tag}_sw", ["sh", "-c", LINKS, "sh", *map(str, sorted(
            self.hosts))]), stdout=subprocess.PIPE, text=True).stdout)
        for k, reader in readers.items():
            reader.wait()
            acct = (rdir / f".acct_{k}").read_text(errors="replace").splitlines()
            lines.append(f"acct_time {k} " + "".join(f"{t} " for t in acct[:1] + acct[-1:]) + "\n")
            lines += [f"acct {k} {line}\n" for line in acct if "-A BD_ACCT" in line]
            (rdir / f".acct_{k}").unlink()
        lines.append(f"time_end {epoch()}\n")
        (rdir / f"snap_{name}.txt").write_text("".join(lines))

    def one_run(self, mode, n, rdir):
        """One run of MODE with N twins into RDIR: 0 done, 1 failed, 2 the
        network could not be built."""
        count = int(n)
        rdir.mkdir(parents=True, exist_ok=True)
        per_host = (count + self.twin_hosts - 1) // self.twin_hosts
        try:
            with open(rdir / "netns.err", "w") as err:
                self.net_up(mode, per_host + 10, err)
        except netns.SetupError:
            print(f"{NAME}: cannot build the network: {last_line(rdir / 'netns.err')}", file=sys.stderr)
            return 2
        env = ["-u", "FASTRTPS_DEFAULT_PROFILES_FILE", "ARMTWIN_TRANSPORT=udp"]
        if mode == "ds":
            env.append(f"ROS_DISCOVERY_SERVER={SUBNET}.1:{DS_PORT}")
        self.snapshot("start", rdir)
        if mode == "ds":
            with open(rdir / "ds.log", "w") as log:
                self.spawn(self.hosts[1], ["nice", "-n", "10", "fast-discovery-server", "-i", "0", "-l", f"{SUBNET}.1",
                                           "-p", str(DS_PORT)], stdout=log, stderr=subprocess.STDOUT)
            time.sleep(1)
        observer = Observer(self, self.hosts[9], rdir / "observer.txt", count, env, snap=("discovered", rdir))
        self.observers.append(observer)
        time.sleep(3)
        self.snapshot("launch", rdir)
        t_first = epoch()
        for i in range(count):
            with open(rdir / f"twin_arm{i}.log", "w") as log:
                self.spawn(self.hosts[2 + i % self.twin_hosts],
                           ["nice", "-n", "10", self.bin / "twin_service", "--twin", f"arm{i}", "--domain", self.domain],
                           env, stdout=log, stderr=subprocess.STDOUT)
        t_last = epoch()
        t_all = observer.await_all(t_last, DISCOVER_TIMEOUT)
        if t_all is None:
            print(f"{NAME}: {mode} N={n}: the observer heard {observer.heard_count()} of {n} twins within "
                  f"{DISCOVER_TIMEOUT} s", file=sys.stderr)
            (rdir / "times.txt").write_text(f"t_first {t_first}\nt_last {t_last}\n")
            self.teardown()
            return 1
        time.sleep(self.settle)
        self.snapshot("settled", rdir)
        time.sleep(self.steady)
        self.snapshot("steady", rdir)
        # The newcomer: a second observer in a settled domain.
        t_new = epoch()
        newcomer = Observer(self, self.hosts[9], rdir / "newcomer.txt", count, env)
        self.observers.append(newcomer)
        t_new_all = newcomer.await_all(t_new, NEWCOMER_TIMEOUT) or ""
        (rdir / "times.txt").write_text(f"t_first {t_first}\nt_last {t_last}\nt_all {t_all}\nt_new {t_new}\n"
                                        f"t_new_all {t_new_all}\n")
        qos = [m.group(0) for line in (rdir / "twin_arm0.log").read_text(errors="replace").splitlines()
               for m in [re.search("QoS profiles .*", line)] if m]
        (rdir / "qos_in_use.txt").write_text(qos[0] + "\n" if qos else "")
        warnings = []
        for f in sorted(rdir.glob("twin_arm*.log")) + sorted(rdir.glob("*.err")):
            warnings += [line + "\n" for line in f.read_text(errors="replace").splitlines()
                         if re.search("warn|error", line, re.I)]
        (rdir / "warnings.txt").write_text("".join(warnings))
        self.teardown()
        return 0

    def run_all(self):
        """Every configuration, --repeats times: the number of failed runs."""
        print(f"{NAME}: modes [{self.modes_text}], N [{self.participants_text}], {self.repeats} repeats, twins on "
              f"{self.twin_hosts} host(s), settle {self.settle_text} s, steady {self.steady_text} s; binaries {self.bin}")
        print(f"  load before: {loadavg()} on {len(os.sched_getaffinity(0))} cores")
        failures = c = 0
        for mode in self.modes:
            for n in self.participants:
                self.domain = 200 + c
                c += 1
                for r in range(1, self.repeats + 1):
                    rdir = self.out / "runs" / f"{mode}-{n}-r{r}"
                    print("  %-9s N=%-3s run %d (domain %d) ... " % (mode, n, r, self.domain), end="", flush=True)
                    rc = self.one_run(mode, n, rdir)
                    if rc == 2:
                        sys.exit(1)
                    failures += rc != 0
                    (rdir / "run.json").write_text(
                        f'{{"mode": "{mode}", "n": {n}, "repeat": {r}, "domain": {self.domain}, "twin_hosts": '
                        f'{self.twin_hosts}, "settle_s": {self.settle_text}, "steady_s": {self.steady_text}, '
                        f'"load": "{loadavg()}"}}\n')
                    times = dict((line.split() + [""])[:2] for line in (rdir / "times.txt").read_text().splitlines())
                    result = (f"all {int(n)} discovered in {float(times['t_all']) - float(times['t_last']):.2f} s"
                              if times.get("t_all") else "FAILED")
                    if times.get("t_new_all"):
                        result += f", newcomer {float(times['t_new_all']) - float(times['t_new']):.2f} s"
                    print(result, flush=True)
        print(f"  load after: {loadavg()}")
        return failures

    def on_exit(self):
        self.teardown()
        left = netns.namespaces(self.tag)
        if left:
            print(f"{NAME}: namespaces left behind: " + "\n".join(left), file=sys.stderr)


# --- the figures ---------------------------------------------------------------
KINDS = ("spdp", "meta", "server", "user", "other")
DISCOVERY = ("spdp", "meta", "server")
LINK_KEYS = ("sent_packets", "sent_bytes", "received_packets", "received_bytes")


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


def read_run(rdir):
    """One run's figures from its directory."""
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
    return run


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
MODE_NAMES = {"multicast": "multicast", "ds": "Discovery Server"}


def fmt(s, digits=0, scale=1.0):
    """median [min–max], the range left out when it rounds to one value."""
    if s is None:
        return "—"
    m, lo, hi = (f"{s[k] / scale:,.{digits}f}" for k in ("median", "min", "max"))
    return m if lo == hi else f"{m} [{lo}–{hi}]"


def figures(out):
    """OUT/results.json (every run's figures and each configuration's
    summary) and OUT/table.md from the runs in OUT/runs; prints the table."""
    runs = [read_run(rdir) for rdir in sorted((out / "runs").iterdir())]
    configs = []
    for key in sorted({(r["mode"], r["n"]) for r in runs}, key=lambda k: (k[1], k[0] != "multicast")):
        rs = [r for r in runs if (r["mode"], r["n"]) == key]
        ok = [r for r in rs if r["discover_s"] is not None]
        c = {"mode": key[0], "n": key[1], "runs": len(rs), "failed": len(rs) - len(ok)}
        c.update({name: stats([f(r) for r in ok]) for name, f in FIGURES.items()})
        configs.append(c)
    write_json(out / "results.json", {"configs": configs, "runs": runs}, indent=1)

    failed = lambda c: f" ({c['failed']} of {c['runs']} runs failed)" if c["failed"] else ""  # noqa: E731
    time_table = [row(["discovery", "N", "the observer hears all N", "a newcomer hears all N",
                       "load average (1 min) at the runs' ends"]), rule(5, compact=True)]
    traffic_table = [row(["discovery", "N", "start until all heard: packets, kB", "start-up excess: kB (discovery)",
                          "steady: packets/s", "steady: kB/s (discovery)", "steady: kB/s on the busiest link"]),
                     rule(7, compact=True)]
    for c in configs:
        loads = sorted(float(r["load"].split()[0]) for r in runs if (r["mode"], r["n"]) == (c["mode"], c["n"]))
        name = MODE_NAMES[c["mode"]]
        time_table.append(row([name, c["n"], f"{fmt(c['discover_s'], 2)} s", f"{fmt(c['newcomer_s'], 2)} s",
                               f"{loads[0]:.1f}–{loads[-1]:.1f}"]) + failed(c))
        traffic_table.append(row([
            name, c["n"], f"{fmt(c['to_discovered_packets'])}, {fmt(c['to_discovered_bytes'], 0, 1e3)}",
            f"{fmt(c['startup_excess_bytes'], 0, 1e3)} ({fmt(c['startup_excess_discovery_bytes'], 0, 1e3)})",
            fmt(c["steady_packets_per_s"], 0),
            f"{fmt(c['steady_bytes_per_s'], 1, 1e3)} ({fmt(c['steady_discovery_bytes_per_s'], 1, 1e3)})",
            fmt(c["steady_busiest_link_bytes_per_s"], 1, 1e3)]) + failed(c))
    table = "\n".join(time_table) + "\n\n" + "\n".join(traffic_table)
    write_atomic(out / "table.md", table + "\n")
    print()
    print(table)
    print(f"\nmedian [range] of the runs; raw figures in {out / 'results.json'}")


# --- the command line ------------------------------------------------------------
def parse(argv):
    """The options, checked as the benchmark needs them; exits 0 (--help), 1
    (a bad option) or 77 (this machine cannot run it)."""
    opts = {"bin": str(ROOT / "build/bin"), "out": str(ROOT / "runs/bench-discovery"), "participants": "8 32",
            "repeats": "3", "steady": "30", "settle": "10", "twin_hosts": "2", "modes": "multicast ds"}
    i = 0
    while i < len(argv):
        if argv[i] in ("-h", "--help"):
            sys.stdout.write(USAGE)
            sys.exit(0)
        if argv[i] not in OPTIONS:
            print(f"{NAME}: unknown option '{argv[i]}'", file=sys.stderr)
            sys.stderr.write(USAGE)
            sys.exit(1)
        if i + 1 == len(argv):
            fail(f"{argv[i]} needs a value")
        opts[OPTIONS[argv[i]]] = argv[i + 1]
        i += 2
    if os.getuid() != 0 or not all(shutil.which(t) for t in ("ip", "iptables-restore", "fast-discovery-server")):
        print("SKIP: needs root, iproute2, iptables and fast-discovery-server (fastdds-tools)")
        sys.exit(77)
    if not os.path.isdir(opts["bin"]):
        fail(f"no directory {opts['bin']}")
    b = Path(os.path.abspath(opts["bin"]))
    for exe in ("twin_service", "twinctl"):
        if not os.access(b / exe, os.X_OK):
            fail(f"no {b / exe}")
    participants, modes = opts["participants"].split(), opts["modes"].split()
    for n in participants:
        if not (n.isdigit() and 1 <= int(n) <= 200):
            fail(f"bad N '{n}'")
    for mode in modes:
        if mode not in ("multicast", "ds"):
            fail(f"a mode is multicast or ds, not '{mode}'")
    if len(modes) * len(participants) > 10:
        fail("at most 10 configurations (domains 200-209)")
    if not re.fullmatch("[1-6]", opts["twin_hosts"]):
        fail("--twin-hosts is 1 to 6")
    try:
        numbers = {"repeats": int(opts["repeats"]), "settle": float(opts["settle"]),
                   "steady": float(opts["steady"])}
    except ValueError as e:
        fail(f"--repeats, --settle and --steady are numbers: {e}")
    out = Path(os.path.abspath(opts["out"]))
    out.mkdir(parents=True, exist_ok=True)
    shutil.rmtree(out / "runs", ignore_errors=True)
    (out / "runs").mkdir()
    return {"bin": b, "out": out, "participants": participants, "modes": modes, "twin_hosts": int(opts["twin_hosts"]),
            "participants_text": opts["participants"], "modes_text": opts["modes"],
            "settle_text": opts["settle"], "steady_text": opts["steady"], **numbers}


def _interrupted(*_):
    raise Interrupted()


def main(argv=None):
    bench = Bench(parse(sys.argv[1:] if argv is None else argv))
    signal.signal(signal.SIGINT, _interrupted)
    signal.signal(signal.SIGTERM, _interrupted)
    try:
        failures = bench.run_all()
        try:
            figures(bench.out)
        except Exception:
            traceback.print_exc()
            failures += 1
    except Interrupted:
        print(f"{NAME}: interrupted", file=sys.stderr)
        bench.on_exit()
        return 130
    except BaseException:
        bench.on_exit()
        raise
    bench.on_exit()
    print(f"namespaces of this run left: {len(netns.namespaces(bench.tag))}")
    if failures:
        print(f"{NAME}: {failures} failure(s)")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
