# shellcheck shell=bash
# The bash scripts' processes, and their way into scripts/armtwin_tools
# (sourced; the stopping itself is armtwin_tools.procs', the one the Python
# scripts use):
#   armtwin_tools MODULE ARGS...  python3 -m armtwin_tools.MODULE ARGS...
#                                 (exec "${ARMTWIN_PYTHON[@]}" armtwin_tools.MODULE
#                                 ARGS... to become it)
#   procs_start LOG CMD...        CMD in the background, stdout and stderr to
#                                 LOG; its pid in PROCS_PID, and tracked
#   procs_track PID...            tracks processes started otherwise (say
#                                 "ip netns exec NS CMD &": it execs CMD, so
#                                 $! is CMD's own pid)
#   procs_run LOG CMD...          procs_start, then waits for CMD (tracked
#                                 meanwhile) and returns its exit status;
#                                 waiting on a background process, the shell
#                                 handles a signal at once (a foreground
#                                 child would hold the trap until it ends)
#   procs_stop GRACE [PID...]     stops those processes (default: every one
#                                 tracked, then forgotten): SIGTERM, then
#                                 SIGKILL to any still running GRACE s later;
#                                 then reaps them. Only this shell's children
#                                 are signalled, so a pid recorded long ago,
#                                 since reused by another process, is left
#                                 alone (call it from the shell that started
#                                 them, not a subshell). Always returns 0.
#   procs_cleanup GRACE [DIR...]  procs_stop GRACE, then rm -rf DIR...: a
#                                 script's cleanup, as its trap on exit
#                                 (trap 'procs_cleanup 10 "$work"' EXIT)

ARMTWIN_SCRIPTS=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
PROCS_PIDS=()
PROCS_PID=

ARMTWIN_PYTHON=(env "PYTHONPATH=$ARMTWIN_SCRIPTS${PYTHONPATH:+:$PYTHONPATH}" /usr/bin/python3 -m)

armtwin_tools() {
  local module=$1
  shift
  "${ARMTWIN_PYTHON[@]}" "armtwin_tools.$module" "$@"
}

procs_start() {
  local log=$1
  shift
  "$@" >"$log" 2>&1 &
  PROCS_PID=$!
  PROCS_PIDS+=("$PROCS_PID")
}

procs_track() { PROCS_PIDS+=("$@"); }

procs_run() {
  procs_start "$@"
  local rc=0
  wait "$PROCS_PID" || rc=$?
  # Reaped: forgotten (the last tracked), so that what is tracked may still run.
  [[ ${#PROCS_PIDS[@]} -eq 0 ]] || unset 'PROCS_PIDS[-1]'
  return $rc
}

procs_stop() {
  local grace=$1 pid
  shift
  local stop=("$@")
  [[ $# -gt 0 ]] || { stop=("${PROCS_PIDS[@]}"); PROCS_PIDS=(); }
  [[ ${#stop[@]} -gt 0 ]] || return 0
  armtwin_tools procs stop --grace "$grace" --parent "$BASHPID" "${stop[@]}" || true
  # wait on a pid that is no child of this shell (any more) returns at once.
  for pid in "${stop[@]}"; do
    [[ -n $pid ]] && { wait "$pid" 2>/dev/null || true; }
  done
  return 0
}

procs_cleanup() {
  procs_stop "$1"
  shift
  [[ $# -eq 0 ]] || rm -rf "$@"
}
