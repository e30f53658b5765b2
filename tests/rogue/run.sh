#!/usr/bin/env bash
# The full rogue suite (issue 16): tests/rogue_test.cpp with RAILSAN_ROGUE_FULL=1 — every keyed
# topic exhausted from its own partitions, one partition, '*', the default partition and 16
# participants; results flooded to a robot; eight kinds of hostile policy text; a 50 000-sample
# flood; a robot's own certificate on a secured fleet. The reduced set runs in the normal ctest
# suite (about 1.5 minutes); this one about 3 minutes on two cores.
#   tests/rogue/run.sh [build-dir]      (default: build; it builds what it needs)
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
build="${1:-$root/build}"
cmake --build "$build" --target rogue_test railsan-rogue railsan-server railsan-agent
RAILSAN_ROGUE_FULL=1 "$build/bin/rogue_test"
