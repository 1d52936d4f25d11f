"""The shared pieces of armtwin's scripts and script tests, one of each:

    procs            starting processes with their logs, stopping a set of them
                     (SIGTERM, then SIGKILL after a grace period), waiting for a
                     twin (twinctl wait), a process's CPU time
    netns            network namespaces: a switched network of "hosts", a lossy
                     link between two, the processes in them, their removal
    tables           median and range summaries, markdown tables, results files
                     written whole or not at all
    discovery_bench  scripts/bench-discovery.sh
    loss_bench       scripts/bench-loss.sh's table

The Python scripts in scripts/ import it (their directory is on sys.path);
the bash scripts run its command lines through scripts/lib/procs.sh's
`armtwin_tools MODULE ARGS...` (python3 -m armtwin_tools.MODULE ARGS...).
Debian's python3 standard library only.
"""
