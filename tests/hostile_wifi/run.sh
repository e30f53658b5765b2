#!/usr/bin/env bash
# The full set of hostile WiFi recordings (issue 16): every generated case, big files included (a
# 192 MB and a 300 MB JSON document, a 60 MB CSV, 17 MiB lines, a 40 MiB JSON string), against
# the real railsan-wifi. Each case must end within its bound, stay under its peak RSS, account for
# every record exactly and write no raw device id. The reduced set runs in the normal ctest suite.
#   tests/hostile_wifi/run.sh [build-dir]      (default: build; it builds what it needs)
# Needs about 400 MB free in $TMPDIR (each file is written, replayed, then removed) and takes
# about 1.5 minutes on two cores.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="${1:-$root/build}"
cmake --build "$build" --target railsan-wifi wifi_hostile_test
RAILSAN_HOSTILE_FULL=1 "$build/bin/wifi_hostile_test" --gtest_brief=0 "--gtest_filter=Generated/HostileRecording.*:RailsanWifi.*"
