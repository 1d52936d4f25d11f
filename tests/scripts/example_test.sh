#!/usr/bin/env bash
# Installs the build into a scratch prefix, builds examples/custom_controller
# against it with find_package(armtwin) alone, and runs it.
#   example_test.sh BUILD_DIR
set -euo pipefail
build=$(cd "$1" && pwd)
src=$(cd "$(dirname "$0")/../.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" > "$work/install.log"
test -f "$work/prefix/lib/cmake/armtwin/armtwinConfig.cmake" || { echo "no armtwinConfig.cmake installed" >&2; exit 1; }
test -d "$work/prefix/share/armtwin/scenarios" || { echo "no scenarios installed" >&2; exit 1; }
cmake -S "$src/examples/custom_controller" -B "$work/example" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$work/prefix" > "$work/configure.log" || { cat "$work/configure.log" >&2; exit 1; }
cmake --build "$work/example" -j"${JOBS:-2}" > "$work/build.log" || { cat "$work/build.log" >&2; exit 1; }
"$work/example/custom_controller"
