#!/usr/bin/env bash
# Installs the Debian packages armtwin needs. Non-interactive and idempotent:
# when everything is present it only checks (a second or so) and installs
# nothing. Must run as root (or with sudo).
#
#   scripts/install-deps.sh                # build, test and run (the default)
#   scripts/install-deps.sh --runtime      # only what the built services and the
#                                          # report need to run (the slim image)
#   scripts/install-deps.sh --containers   # the default set, and a container engine
#                                          # for docker/test-in-container.sh
#
# --containers adds podman, runc, podman-compose and debootstrap, unless a
# Docker engine answers `docker info` (test-in-container.sh then uses it).
#
# Keep these lists the single source of truth; docker/Dockerfile installs
# through this script too.
set -euo pipefail

# Build toolchain, libraries (with the CMake names used in CMakeLists.txt),
# and the tools the scripts and tests call.
build_packages=(
  # toolchain
  ca-certificates g++ make cmake pkg-config
  # physics and linear algebra: Eigen3::Eigen, pkg-config ode (double)
  libeigen3-dev libode-dev
  # DDS: fastrtps, fastcdr, the fastdds CLI and the IDL compiler (Java)
  libfastrtps-dev libfastcdr-dev fastdds-tools fastddsgen default-jre-headless
  # a second DDS vendor for the interop test (tests/interop): Cyclone DDS's C library and idlc
  cyclonedds-dev cyclonedds-tools
  # CLI, config, logging, JSON
  libcli11-dev libyaml-cpp-dev libspdlog-dev nlohmann-json3-dev
  # tests and benchmarks (pgrep and ps for the process tests)
  libgtest-dev libgmock-dev libbenchmark-dev procps
  # the result files checked against their schemas (docs/schema)
  python3-jsonschema
  # the network-namespace test (several "hosts" on one machine, no multicast)
  iproute2 iptables
  # DDS Security's CA, identities and signed permissions (scripts/make-pki.sh)
  openssl
  # twin_view: its HTTP server, three.js for the page, and the browser test's
  # headless Chromium driven over the DevTools protocol
  libcpp-httplib-dev libjs-three chromium python3-websocket
  # report figures
  python3 python3-matplotlib
  # coverage-guided fuzzing (scripts/fuzz.sh): clang, its libFuzzer and
  # sanitizer runtimes, and libFuzzer's headers
  clang-14 libclang-rt-14-dev libfuzzer-14-dev
)
# What the executables link (Debian 12's names) and what scripts/run.sh and
# scripts/report.py call. python3-munkres answers python3-fonttools's
# "python3-scipy | python3-munkres", which would otherwise pull SciPy and,
# through pythran, g++ (172 packages instead of 110).
runtime_packages=(
  libfastrtps2.9 libfastcdr1 libode8 libspdlog1.10 libyaml-cpp0.7
  python3 python3-matplotlib python3-munkres procps openssl
  libcpp-httplib0.11 libjs-three
)
# A container engine where no Docker engine runs: rootful podman, with runc
# (see docker/podman/containers.conf), podman-compose, and debootstrap to make
# the debian:bookworm base image where no registry is reachable; the dnsname
# plugin lets containers on a podman network find each other by service name
# (docker/compose.discovery.yaml's ROS_DISCOVERY_SERVER=discovery:11811).
container_packages=(podman runc podman-compose debootstrap containernetworking-plugins iptables
  golang-github-containernetworking-plugin-dnsname)

mode=build
containers=0
for arg in "$@"; do
  case "$arg" in
    --runtime) mode=runtime ;;
    --containers) containers=1 ;;
    -h|--help) sed -n '2,16p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "install-deps: unknown option '$arg' (see --help)" >&2; exit 2 ;;
  esac
done

if [[ $mode == runtime ]]; then packages=("${runtime_packages[@]}"); else packages=("${build_packages[@]}"); fi
if [[ $containers -eq 1 ]]; then
  if command -v docker >/dev/null && docker info >/dev/null 2>&1; then
    echo "install-deps: a Docker engine answers; no podman needed"
  else
    packages+=("${container_packages[@]}")
  fi
fi

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${db:Status-Status}' "$p" 2>/dev/null || true)
  [[ "$status" == "installed" ]] || missing+=("$p")
done

if [[ ${#missing[@]} -eq 0 ]]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

sudo_cmd=()
if [[ $(id -u) -ne 0 ]]; then
  command -v sudo >/dev/null || { echo "install-deps: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  sudo_cmd=(sudo)
fi

echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -q
"${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
echo "install-deps: done"
