#!/usr/bin/env bash
# The whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer (and LeakSanitizer):
# configures build-sanitize/ (-DRAILSAN_SANITIZE=address,undefined, -O1 with line tables),
# builds it and runs every CTest test. Needs what deploy/build.sh installs (gcc's libasan/libubsan).
#
#   tests/sanitize.sh                 build, then run every test
#   tests/sanitize.sh -R dds_runtime  extra arguments go to ctest
#
# Every process the tests start (railsan, railsan-server, railsan-agent, railsan-wifi, and what
# `railsan run` starts in turn) is a sanitized binary from build-sanitize/bin and inherits the
# options below. Reports are written to files (build-sanitize/sanitizer-reports/<exe>.<pid>), not
# to stderr, so that a report from a child whose exit status a test does not check (killed agents,
# a server expected to exit 1) still counts: the script fails when ctest fails or when any report
# file exists, and prints the reports. Leaks inside third-party libraries are suppressed narrowly
# by tests/sanitize.supp.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="$root/build-sanitize"
reports="$build/sanitizer-reports"

start=$(date +%s)
# -O1 -g1 (line tables only): half the compile time of -O2 -g with these sanitizers, and reports
# still name file:line. No benchmarks: nothing runs them here.
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
  -DRAILSAN_SANITIZE=address,undefined -DRAILSAN_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$build" -j "$(nproc)"
built=$(date +%s)
echo "sanitize: built in $((built - start)) s"

rm -rf "$reports"
mkdir -p "$reports"
common="halt_on_error=1:exitcode=86:log_path=$reports/report:log_exe_name=1"
export ASAN_OPTIONS="$common:detect_leaks=1:check_initialization_order=1:strict_init_order=1:detect_stack_use_after_return=0"
export UBSAN_OPTIONS="$common:print_stacktrace=1"
export LSAN_OPTIONS="suppressions=$root/tests/sanitize.supp:print_suppressions=0"

status=0
ctest --test-dir "$build" --output-on-failure -j2 "$@" || status=$?
echo "sanitize: tests ran in $(($(date +%s) - built)) s"

shopt -s nullglob
found=("$reports"/report.*)
if ((${#found[@]} > 0)); then
  for f in "${found[@]}"; do
    echo "==== sanitizer report: $(basename "$f")"
    cat "$f"
  done
  echo "sanitize: FAILED: ${#found[@]} sanitizer report(s) (above; files in $reports)" >&2
  exit 1
fi
if ((status != 0)); then
  echo "sanitize: FAILED: ctest exited $status" >&2
  exit "$status"
fi
echo "sanitize: all tests passed, no sanitizer reports"
