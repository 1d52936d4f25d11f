#!/bin/bash
# scripts/chromium-version.sh VERSION DIR: unpacks Debian's chromium
# VERSION (as `apt-cache policy chromium` lists them, e.g. bookworm's
# 150.0.7871.100-1~deb12u1) into DIR, without installing it, and prints
# the binary's path, to run the browser test against another Chromium:
#
#   ARMTWIN_CHROMIUM=$(scripts/chromium-version.sh 150.0.7871.100-1~deb12u1 /tmp/chr150) \
#     ctest --test-dir build -R twin_view_browser
#
# It needs the archive that holds VERSION in apt's sources (apt-get download).
set -euo pipefail
if [[ $# -ne 2 ]]; then
  echo "usage: $0 VERSION DIR" >&2
  exit 1
fi
version=$1
dir=$2
mkdir -p "$dir"
cd "$dir"
rm -f ./*.deb
apt-get download "chromium=$version" "chromium-common=$version" >&2
rm -rf root
for deb in ./*.deb; do dpkg-deb -x "$deb" root; done
binary="$PWD/root/usr/lib/chromium/chromium"
"$binary" --version >&2
echo "$binary"
