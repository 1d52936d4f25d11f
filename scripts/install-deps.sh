#!/usr/bin/env bash
# Installs every Debian package armtwin needs to build, test and run.
# Non-interactive and idempotent: when everything is present it only checks
# (a second or so) and installs nothing. Must run as root (or with sudo).
set -euo pipefail

# Build toolchain, libraries (with the CMake names used in CMakeLists.txt),
# and the tools the scripts call. Keep this list the single source of truth;
# docker/Dockerfile installs through this script too.
packages=(
  # toolchain
  ca-certificates g++ make cmake pkg-config
  # physics and linear algebra: Eigen3::Eigen, pkg-config ode (double)
  libeigen3-dev libode-dev
  # DDS: fastrtps, fastcdr, the fastdds CLI and the IDL compiler (Java)
  libfastrtps-dev libfastcdr-dev fastdds-tools fastddsgen default-jre-headless
  # CLI, config, logging, JSON
  libcli11-dev libyaml-cpp-dev libspdlog-dev nlohmann-json3-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # report figures
  python3 python3-matplotlib
)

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
