#!/usr/bin/env bash
# Discovery Server or multicast: what discovery costs, in time and traffic,
# idle twins on "hosts" of network namespaces (as root; exits 77 where it
# cannot run). The benchmark is scripts/armtwin_tools/discovery_bench.py:
# its description there, its options with --help.
set -uo pipefail
# shellcheck source-path=SCRIPTDIR source=lib/procs.sh
source "$(dirname "${BASH_SOURCE[0]}")/lib/procs.sh"
exec "${ARMTWIN_PYTHON[@]}" armtwin_tools.discovery_bench "$@"
