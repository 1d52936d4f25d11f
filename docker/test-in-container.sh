#!/usr/bin/env bash
# Runs armtwin's tests in containers, with docker or podman (whichever runs):
#   1. makes the debian:bookworm base image if it is absent: pulled where a
#      registry answers, else debootstrap + import (no registry here);
#   2. builds docker/Dockerfile's test target and runs the whole ctest suite
#      in a container;
#   3. builds the runtime image and brings up docker/compose.yaml: twin,
#      disturbance and agent each in its own container, DDS over UDP on the
#      compose network; a short training under the loads, the paper suite and
#      the report, written to the runs volume; checks the report; tears down;
#   4. the failure case: kills the twin container in the middle of a composed
#      run, which must fail loudly (compose and the agent exit non-zero),
#      not hang;
#   5. shared memory between containers: a twin and a client with host
#      networking and host IPC, ARMTWIN_TRANSPORT=shm; neither a UDP client
#      nor one without host IPC may reach the twin (twinctl wait).
# What the twin held and when training began are read from the twin's
# statuses (run.sh's OUT/status, twinctl wait) and the run's files, never
# from a container's log.
# Exits non-zero on any failure; everything it started is removed on exit.
# It first probes whether this machine can run containers at all (--probe)
# and stops with the reason if not.
#
# Usage: docker/test-in-container.sh [options]
#   --probe                  only say, in one line, whether containers run here:
#                            exit 0 they do; 1 they cannot (e.g. inside an
#                            unprivileged container), with the reason; 3 no
#                            engine is installed yet, but the machine can mount,
#                            make device nodes and exec as podman and
#                            debootstrap need (scripts/install-deps.sh --containers)
#   --engine docker|podman   the container engine (default: docker if its engine
#                            answers `docker info`, else podman)
#   --skip-suite             skip step 2 (the ctest suite in a container)
#   --skip-compose           skip steps 3-5
#   --keep                   leave the containers of a failed step for inspection
#   --runs DIR               host directory for the runs volume (default runs/containers)
#   --domain N               first of the three DDS domain ids it uses (default 120)
# Environment: JOBS (build jobs, 2), ARMTWIN_NATIVE (ON: -march=native in the
# images; default OFF, portable), CONTAINERS_CONF (podman: default
# docker/podman/containers.conf).
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"

engine=""
probe_only=0
run_suite=1
run_compose=1
keep=0
runs_dir=$root/runs/containers
domain=120
base_image=docker.io/library/debian:bookworm

die() { echo "test-in-container: $*" >&2; exit 1; }
say() { echo "test-in-container: $*"; }
need_value() { [[ $# -ge 2 && -n "$2" ]] || die "$1 needs a value"; }
while [[ $# -gt 0 ]]; do
  case "$1" in
    --probe) probe_only=1 ;;
    --engine) need_value "$@"; engine=$2; shift ;;
    --skip-suite) run_suite=0 ;;
    --skip-compose) run_compose=0 ;;
    --keep) keep=1 ;;
    --runs) need_value "$@"; runs_dir=$2; shift ;;
    --domain) need_value "$@"; domain=$2; shift ;;
    -h|--help) sed -n '2,40p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
  shift
done
[[ "$domain" =~ ^[0-9]+$ && "$domain" -le 230 ]] || die "--domain must be 0-230 (it uses N, N+1, N+2), got '$domain'"

# --- can containers run here? ------------------------------------------------
# A real try of what the run needs, not a guess from the environment: mount
# in a new mount namespace (rootful podman mounts its layers and /proc so);
# where the base image must be made, debootstrap's own check of its target
# directory (a device node that works, a script that runs); and the engine
# running a container of a throwaway image made from this machine's
# /bin/true. Prints one line; returns 0 (yes), 1 (no) or 3 (no engine yet).
probe() {
  local tmp=${TMPDIR:-/var/tmp} scratch err
  scratch=$(mktemp -d "$tmp/armtwin-probe.XXXXXX" 2>/dev/null) \
    || { echo "no: cannot make a scratch directory in $tmp"; return 1; }
  # One line of an error: its last non-empty line.
  oneline() { tr -s '\n' '\n' <<<"$1" | tail -n 1; }
  local e=$engine
  if [[ -z "$e" ]]; then
    if command -v docker >/dev/null && docker info >/dev/null 2>&1; then e=docker
    elif command -v podman >/dev/null; then e=podman; fi
  fi
  local root=0
  [[ $(id -u) -ne 0 ]] || root=1
  if [[ "$e" != docker && $root -eq 1 ]]; then
    mkdir -p "$scratch/mnt"
    if ! err=$(unshare --mount --fork mount -t tmpfs armtwin-probe "$scratch/mnt" 2>&1); then
      rm -rf "$scratch"
      echo "no: cannot mount in a new mount namespace, as a container engine must ($(oneline "$err"))"
      return 1
    fi
  fi
  local base_present=0
  [[ -z "$e" ]] || ! "$e" image inspect "$base_image" >/dev/null 2>&1 || base_present=1
  if [[ $base_present -eq 0 && $root -eq 1 ]]; then
    # debootstrap's check_sane_mount, in the directory it would use.
    if ! err=$( { mknod "$scratch/test-dev-null" c 1 3 && echo test >"$scratch/test-dev-null"; } 2>&1); then
      rm -rf "$scratch"
      echo "no: debootstrap could not make the base image in $tmp: no working device node there, mounted nodev or no CAP_MKNOD ($(oneline "$err"))"
      return 1
    fi
    printf '#!/bin/sh\n:\n' >"$scratch/test-exec" && chmod +x "$scratch/test-exec"
    if ! err=$("$scratch/test-exec" 2>&1); then
      rm -rf "$scratch"
      echo "no: debootstrap could not make the base image in $tmp: a script there does not run, mounted noexec ($(oneline "$err"))"
      return 1
    fi
  fi
  rm -rf "$scratch"
  if [[ -z "$e" ]]; then
    echo "no engine yet: neither a Docker engine (docker info) nor podman is installed; this machine can mount, make device nodes and exec as podman and debootstrap need"
    return 3
  fi
  # The engine runs a container: a throwaway image of /bin/true and its libraries.
  local image=localhost/armtwin-probe:$$ files
  files=$(ldd /bin/true | awk '$1 ~ /^\// {print substr($1, 2)} $3 ~ /^\// {print substr($3, 2)}')
  if ! err=$(tar -C / -ch bin/true $files 2>/dev/null | "$e" import - "$image" 2>&1 >/dev/null); then
    echo "no: $e cannot import an image ($(oneline "$err"))"
    return 1
  fi
  err=$("$e" run --rm --network none "$image" /bin/true 2>&1)
  local rc=$?
  "$e" rmi -f "$image" >/dev/null 2>&1 || true
  if [[ $rc -ne 0 ]]; then
    echo "no: $e cannot run a container here ($(oneline "$err"))"
    return 1
  fi
  echo "yes: $e ran a container$([[ $base_present -eq 1 ]] && echo ", $base_image present" || echo "; debootstrap can make $base_image in $tmp")"
}

# --- the engine ------------------------------------------------------------
# This machine's podman settings (runc, cgroupfs, lowered ulimits) unless the
# caller has their own; the probe runs with them too.
export CONTAINERS_CONF=${CONTAINERS_CONF:-$root/docker/podman/containers.conf}
if [[ $probe_only -eq 1 ]]; then
  rc=0
  line=$(probe) || rc=$?
  echo "test-in-container: containers here: $line"
  exit "$rc"
fi
if [[ -z "$engine" ]]; then
  if command -v docker >/dev/null && docker info >/dev/null 2>&1; then
    engine=docker
  elif command -v podman >/dev/null; then
    engine=podman
  else
    die "neither a Docker engine (docker info) nor podman is available; scripts/install-deps.sh --containers installs podman"
  fi
fi
build_flags=()
case "$engine" in
  docker)
    docker info >/dev/null 2>&1 || die "--engine docker: no Docker engine answers 'docker info'"
    if docker compose version >/dev/null 2>&1; then compose=(docker compose)
    elif command -v docker-compose >/dev/null; then compose=(docker-compose)
    else die "no 'docker compose' plugin or docker-compose"; fi
    ;;
  podman)
    command -v podman >/dev/null || die "--engine podman: podman is not installed (scripts/install-deps.sh --containers)"
    command -v podman-compose >/dev/null || die "podman-compose is not installed (scripts/install-deps.sh --containers)"
    # Builds in a chroot (no nested runtime), with the host's network to reach
    # Debian's archive.
    build_flags=(--isolation chroot --network host)
    compose=(podman-compose)
    ;;
  *) die "--engine must be docker or podman, got '$engine'" ;;
esac
say "engine: $engine ($("$engine" --version)), compose: ${compose[*]}"
probe_line=$(probe) || die "this machine cannot run the container tests: ${probe_line#no: }"
say "containers here: $probe_line"

# --- cleanup: every container and compose project started here ------------
projects=()
containers=()
cleanup() {
  local rc=$?
  trap - EXIT INT TERM
  if [[ $rc -ne 0 && $keep -eq 1 ]]; then
    say "FAILED (exit $rc); --keep: left ${containers[*]} ${projects[*]}"
    exit "$rc"
  fi
  local c p
  for c in "${containers[@]}"; do "$engine" rm -f "$c" >/dev/null 2>&1 || true; done
  for p in "${projects[@]}"; do compose_down "$p"; done
  [[ $rc -eq 0 ]] || echo "test-in-container: FAILED (exit $rc)" >&2
  exit "$rc"
}
trap cleanup EXIT
trap 'echo "test-in-container: interrupted" >&2; exit 130' INT TERM

compose_in() { local p=$1; shift; "${compose[@]}" -p "$p" -f "$root/docker/compose.yaml" "$@"; }
# Down, and the project's network too (podman-compose 1.0.3's down leaves it).
compose_down() {
  compose_in "$1" down -t 5 >/dev/null 2>&1 || true
  local net
  for net in $("$engine" network ls -q --filter "label=com.docker.compose.project=$1" 2>/dev/null); do
    "$engine" network rm "$net" >/dev/null 2>&1 || true
  done
}
# The container of compose project $1's service $2 (both engines label them).
container_of() {
  "$engine" ps -a --filter "label=com.docker.compose.project=$1" --filter "label=com.docker.compose.service=$2" \
    --format '{{.Names}}' | head -n 1
}
exit_code_of() { "$engine" inspect -f '{{.State.ExitCode}}' "$1"; }
running() { [[ "$("$engine" inspect -f '{{.State.Running}}' "$1" 2>/dev/null)" == true ]]; }
# Prints the state and the last lines of every container of a project.
show_project() {
  local p=$1 s c
  for s in twin disturbance agent; do
    c=$(container_of "$p" "$s")
    [[ -n "$c" ]] || continue
    echo "--- $s ($c): running=$("$engine" inspect -f '{{.State.Running}}' "$c") exit=$(exit_code_of "$c")" >&2
    "$engine" logs "$c" 2>&1 | tail -n 15 >&2
  done
}

declare -A took
timed() {
  local name=$1; shift
  local t0
  t0=$(date +%s)
  "$@"
  took[$name]=$(( $(date +%s) - t0 ))
  say "$name: ${took[$name]} s"
}

# --- 1. the base image --------------------------------------------------------
# The first Debian mirror this machine's apt uses, else deb.debian.org.
debian_mirror() {
  local uri
  uri=$(cat /etc/apt/sources.list.d/*.sources 2>/dev/null | awk '$1 == "URIs:" && $2 !~ /security/ {print $2; exit}' || true)
  [[ -n "$uri" ]] || uri=$(awk '$1 == "deb" && $2 !~ /security/ {print $2; exit}' /etc/apt/sources.list 2>/dev/null || true)
  echo "${uri:-http://deb.debian.org/debian}"
}
make_base_image() {
  if "$engine" image inspect "$base_image" >/dev/null 2>&1; then
    say "base image $base_image present"
    return
  fi
  if "$engine" pull "$base_image"; then return; fi
  say "no registry answers: making $base_image with debootstrap"
  command -v debootstrap >/dev/null || die "debootstrap is not installed (scripts/install-deps.sh --containers)"
  [[ $(id -u) -eq 0 ]] || die "debootstrap needs root"
  local mirror dir
  mirror=$(debian_mirror)
  dir=$(mktemp -d "${TMPDIR:-/var/tmp}/armtwin-bookworm.XXXXXX")
  debootstrap --variant=minbase bookworm "$dir" "$mirror" >"$dir.log" 2>&1 \
    || { tail -n 20 "$dir.log" >&2; rm -rf "$dir" "$dir.log"; die "debootstrap from $mirror failed"; }
  # The sources of Debian's own image: the release, its updates, security.
  rm -f "$dir/etc/apt/sources.list"
  cat >"$dir/etc/apt/sources.list.d/debian.sources" <<EOF
Types: deb
URIs: $mirror
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: ${mirror%/debian}/debian-security
Suites: bookworm-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
  rm -rf "$dir"/var/cache/apt/archives/*.deb "$dir"/var/lib/apt/lists/*
  tar -C "$dir" -c . | "$engine" import --change 'CMD ["bash"]' - "$base_image" >/dev/null
  rm -rf "$dir" "$dir.log"
  say "made $base_image from $mirror"
}

# The checkout's commit, "-dirty" with uncommitted changes; "unknown" outside git.
source_commit() {
  local c
  c=$(git -C "$root" rev-parse --short HEAD 2>/dev/null) || { echo unknown; return; }
  git -C "$root" diff --quiet HEAD 2>/dev/null || c+=-dirty
  echo "$c"
}
# Builds docker/Dockerfile's $1 stage as armtwin:$1, and removes the image
# that tag named before, if it changed (old images would pile up otherwise).
build_target() {
  local target=$1 old new
  old=$("$engine" image inspect -f '{{.Id}}' "armtwin:$target" 2>/dev/null || true)
  "$engine" build "${build_flags[@]}" -f docker/Dockerfile --target "$target" \
    --build-arg "JOBS=${JOBS:-2}" --build-arg "ARMTWIN_NATIVE=${ARMTWIN_NATIVE:-OFF}" \
    --build-arg "ARMTWIN_COMMIT=$(source_commit)" -t "armtwin:$target" .
  new=$("$engine" image inspect -f '{{.Id}}' "armtwin:$target")
  if [[ -n "$old" && "$old" != "$new" ]]; then "$engine" rmi "$old" >/dev/null 2>&1 || true; fi
  say "armtwin:$target is $("$engine" image inspect -f '{{.Size}}' "armtwin:$target" | awk '{printf "%.0f MB", $1 / 1e6}')"
}

# --- 2. the suite in a container ----------------------------------------------
run_suite_in_container() {
  local name=armtwin-tests-$$
  containers+=("$name")
  "$engine" run --name "$name" --shm-size 512m -e "JOBS=${JOBS:-2}" armtwin:test \
    || die "the ctest suite failed in the container (see above)"
  "$engine" rm -f "$name" >/dev/null
}

# --- 3. the composed run --------------------------------------------------------
# Brings up twin, disturbance and agent as project $1 on domain $2, writing to
# $runs_dir/$3; the compose exit code in $compose_rc. $4: a command to run
# in the background meanwhile (the fault).
compose_rc=0
compose_up() {
  local p=$1 d=$2 run=$3
  projects+=("$p")
  mkdir -p "$runs_dir"
  compose_rc=0
  ARMTWIN_DOMAIN=$d ARMTWIN_RUNS=$runs_dir ARMTWIN_RUN=$run ARMTWIN_TRANSPORT=udp \
    timeout 1200 "${compose[@]}" -p "$p" -f "$root/docker/compose.yaml" up --no-build \
    --abort-on-container-exit --exit-code-from agent twin disturbance agent >"$runs_dir/$run.compose.log" 2>&1 \
    || compose_rc=$?
  return "$compose_rc"
}

# A PNG starts with its 8-byte signature.
is_png() { [[ "$(head -c 8 "$1" | od -An -tx1 | tr -d ' \n')" == "89504e470d0a1a0a" ]]; }

composed_run() {
  local p=armtwin-compose-$$ run out
  run=compose-$(date +%Y%m%d-%H%M%S)
  out=$runs_dir/$run
  compose_up "$p" "$domain" "$run" || true
  local agent twin
  agent=$(container_of "$p" agent)
  twin=$(container_of "$p" twin)
  local failed=""
  [[ $compose_rc -eq 0 ]] || failed+=" compose up exited $compose_rc;"
  [[ -n "$agent" && $(exit_code_of "$agent") -eq 0 ]] || failed+=" the agent container did not exit 0;"
  if [[ -n "$failed" ]]; then
    tail -n 40 "$runs_dir/$run.compose.log" >&2
    show_project "$p"
    die "composed run:$failed log $runs_dir/$run.compose.log"
  fi
  # The report the agent wrote, on the host through the volume.
  local report=$out/suite/report.md f figures
  [[ -s "$report" ]] || die "composed run: no $report"
  local section
  for section in "## Results" "## Goals (the policy)" "## Figures"; do
    grep -qF "$section" "$report" || die "composed run: report.md lacks '$section'"
  done
  figures=$(grep -o '](figures/[^)]*)' "$report" | sed 's/^](//; s/)$//')
  [[ -n "$figures" ]] || die "composed run: report.md references no figure"
  for f in $figures; do is_png "$out/suite/$f" || die "composed run: $f is not a PNG"; done
  grep -q "services started elsewhere (--external-services, DDS transport udp)" "$report" \
    || die "composed run: the report does not say the services ran elsewhere over UDP"
  [[ $(wc -l <"$out/train/metrics.csv") -gt 40 ]] || die "composed run: train/metrics.csv has too few episodes"
  [[ -s "$out/train/policy.ckpt" ]] || die "composed run: no trained policy"
  grep -q '"environment": "DDS twin' "$out/suite/suite.json" || die "composed run: the suite did not run over DDS"
  # The twin, in its own container, held the loads from the disturbance
  # container when training started, and none, all cancelled ('*') by the
  # agent's, when the suite started: its statuses as run.sh kept them
  # (twinctl wait's output). It was set to UDP only, and the agent reached it.
  local st=$out/status
  # scenarios/all_channels.yaml (compose.yaml's default): tip_wrench and joint_load,
  # in either order.
  grep -qF " disturbances 2 active (2 accepted, 0 rejected)" "$st/train.txt" \
    && grep -qE " last disturbance '(tip_wrench|joint_load)'" "$st/train.txt" \
    || die "composed run: the twin did not hold the loads when training started: $(cat "$st/train.txt" 2>&1)"
  # (the training's own envelope draws count as accepted too)
  grep -qE " disturbances 0 active \([0-9]+ accepted, 0 rejected\)" "$st/suite.txt" \
    && grep -qF " last disturbance '*'" "$st/suite.txt" \
    || die "composed run: the loads were not cancelled before the suite: $(cat "$st/suite.txt" 2>&1)"
  local twin_env
  twin_env=$("$engine" inspect -f '{{range .Config.Env}}{{println .}}{{end}}' "$twin")
  grep -qx "ARMTWIN_TRANSPORT=udp" <<<"$twin_env" || die "composed run: the twin was not set to UDP only"
  compose_down "$p"
  say "composed run passed: $report"
}

# --- 4. a service container that dies ------------------------------------------
composed_run_twin_dies() {
  local p=armtwin-fault-$$ run=fault-$(date +%Y%m%d-%H%M%S)
  projects+=("$p")  # compose_up runs in a subshell: record it here for the cleanup
  compose_up "$p" $((domain + 1)) "$run" &
  local up=$! agent="" twin="" i started=0
  # Kill the twin once the agent has started training over DDS: an episode
  # is in the run's metrics.csv, on the host through the runs volume (a
  # quick training is short: the twin may die in training or in the suite).
  local metrics=$runs_dir/$run/train/metrics.csv deadline=$(( $(date +%s) + 600 ))
  while [[ $(date +%s) -lt $deadline ]] && kill -0 "$up" 2>/dev/null; do
    [[ -n "$agent" ]] || agent=$(container_of "$p" agent)
    if [[ -n "$agent" && $(wc -l <"$metrics" 2>/dev/null || echo 0) -ge 2 ]]; then
      started=1
      break
    fi
    sleep 0.2
  done
  [[ $started -eq 1 ]] || { wait "$up" || true; die "fault run: the agent never started training"; }
  twin=$(container_of "$p" twin)
  say "fault run: killing $twin, the agent having started training"
  "$engine" kill "$twin" >/dev/null
  local t0 rc=0
  t0=$(date +%s)
  wait "$up" || rc=$?
  local took_up=$(( $(date +%s) - t0 ))
  # compose up must have failed; the agent must fail too, by itself, within
  # its DDS timeouts, even where compose leaves it running: a twin that does
  # not answer within 10 s is lost, then agent_service train waits
  # --reconnect-timeout (60 s by default) for it to answer again. Counted
  # from the kill, with 50 s for run.sh to report; compose may return at once.
  local limit=$(( 10 + 60 + 50 ))
  while running "$agent" && [[ $(( $(date +%s) - t0 )) -lt $limit ]]; do sleep 0.5; done
  running "$agent" && { show_project "$p"; die "fault run: the agent still runs $limit s after the twin died"; }
  local agent_rc
  agent_rc=$(exit_code_of "$agent")
  local agent_log
  agent_log=$("$engine" logs "$agent" 2>&1)
  if [[ $rc -eq 0 || $agent_rc -eq 0 ]]; then
    show_project "$p"
    die "fault run: compose exited $rc and the agent $agent_rc after the twin died; both must fail"
  fi
  grep -q "run.sh: FAILED" <<<"$agent_log" || die "fault run: the agent did not say it failed"
  say "fault run passed: compose up exited $rc ${took_up} s after the twin died; agent exited $agent_rc:"
  grep -E "\[error\]|^run.sh: .*(failed|FAILED)" <<<"$agent_log" | tail -n 3 | sed "s/^/    /"
  compose_down "$p"
}

# --- 5. shared memory between containers ----------------------------------------
shm_between_containers() {
  local d=$((domain + 2)) twin=armtwin-shm-twin-$$ client=armtwin-shm-client-$$ out rc=0
  containers+=("$twin" "$client")
  "$engine" run -d --name "$twin" --network host --ipc host -e ARMTWIN_TRANSPORT=shm armtwin:runtime \
    twin_service --domain "$d" --mode lockstep >/dev/null
  out=$("$engine" run --name "$client" --network host --ipc host -e ARMTWIN_TRANSPORT=shm armtwin:runtime \
    agent_service evaluate --controller pd --trajectory circle2d --domain "$d" --out /tmp/pd 2>&1) || rc=$?
  [[ $rc -eq 0 ]] || { echo "$out" | tail -n 10 >&2; "$engine" logs "$twin" | tail -n 10 >&2;
    die "shm: a PD evaluation over shared memory between two containers failed"; }
  say "shm: $(grep -E 'RMSE' <<<"$out" | tail -n 1)"
  "$engine" rm -f "$client" >/dev/null
  # The twin speaks shared memory only (so the evaluation did too): a UDP
  # client on the same host network does not reach it (twinctl wait: exit 2,
  # no twin answered) ...
  rc=0
  out=$("$engine" run --rm --network host --ipc host -e ARMTWIN_TRANSPORT=udp armtwin:runtime \
    twinctl wait --domain "$d" --timeout 3 2>&1) || rc=$?
  [[ $rc -eq 2 ]] || die "shm: a UDP-only client reached the shared-memory twin (twinctl wait exit $rc): $out"
  # ... and the same client as the evaluation's, without host IPC, has no
  # shared memory with the twin.
  rc=0
  out=$("$engine" run --rm --network host -e ARMTWIN_TRANSPORT=shm armtwin:runtime \
    twinctl wait --domain "$d" --timeout 3 2>&1) || rc=$?
  [[ $rc -eq 2 ]] || die "shm: a client without --ipc host reached the twin over shared memory (twinctl wait exit $rc): $out"
  say "shm: neither a UDP client nor one without --ipc host reaches the twin, as expected"
  "$engine" rm -f "$twin" >/dev/null
}

start=$(date +%s)
timed base_image make_base_image
if [[ $run_suite -eq 1 ]]; then
  timed build_test_image build_target test
  timed suite_in_container run_suite_in_container
fi
if [[ $run_compose -eq 1 ]]; then
  timed build_runtime_image build_target runtime
  timed composed_run composed_run
  timed fault_run composed_run_twin_dies
  timed shm_run shm_between_containers
fi
# Stale build stages (untagged, under no image) would pile up, ~2 GB each.
"$engine" image prune -f --filter label=org.armtwin.stage=build >/dev/null 2>&1 || true
summary=""
for k in base_image build_test_image suite_in_container build_runtime_image composed_run fault_run shm_run; do
  [[ -z "${took[$k]:-}" ]] || summary+=" $k ${took[$k]} s,"
done
say "passed in $(( $(date +%s) - start )) s ($engine):${summary%,}"
