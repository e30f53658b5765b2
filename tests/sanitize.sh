#!/usr/bin/env bash
# The test suite under AddressSanitizer + UndefinedBehaviorSanitizer (and LeakSanitizer):
# configures build-sanitize/ (-DRAILSAN_SANITIZE=address,undefined, -O1 with line tables),
# builds it and runs the tests with it. Needs what deploy/build.sh installs (gcc's libasan/libubsan).
#
#   tests/sanitize.sh                 build, then every in-process test (ctest label `unit`), the
#                                     Python module's suite (label `python`) and a sample of the
#                                     multi-process ones (the list below) (CI)
#   tests/sanitize.sh --all           build, then every test, all multi-process ones too
#   tests/sanitize.sh -R DdsRuntime   extra arguments go to ctest (one run, complete leak stacks)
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

# The multi-process test programs the default run has no test of in its sample (below): not built
# then (about a minute of a cold build); --all and tests chosen by hand build every one.
unsampled_programs="run_children_test;policy_conformance_test;shm_ownership_test;experiment_test;dashboard_browser_test"
skip=
[[ $# -eq 0 ]] && skip=$unsampled_programs

start=$(date +%s)
# -O1 -g1 (line tables only): half the compile time of -O2 -g with these sanitizers, and reports
# still name file:line. No benchmarks: nothing runs them here.
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
  -DRAILSAN_SANITIZE=address,undefined -DRAILSAN_BUILD_BENCHMARKS=OFF -DRAILSAN_SKIP_TEST_PROGRAMS="$skip" >/dev/null
cmake --build "$build" -j "$(nproc)"
built=$(date +%s)
echo "sanitize: built in $((built - start)) s"

rm -rf "$reports"
mkdir -p "$reports"
# Any report ends its process with status 86 and goes to its own file (<exe>.<pid>).
common="halt_on_error=1:exitcode=86:log_path=$reports/report:log_exe_name=1"
# new_delete_type_mismatch=0: Fast DDS 2.9.1 itself deletes every DataReader's statistics part with
# the wrong size (allocated as 64 bytes in StatisticsReaderImpl::StatisticsReaderImpl, freed as 56
# in RTPSReader::~RTPSReader, both inside libfastrtps), so every DDS process would abort at exit.
# ASan cannot suppress this check per library; for the project's own code, -Wall -Werror's
# -Wdelete-non-virtual-dtor catches the usual cause (delete through a base without a virtual
# destructor) at compile time.
export ASAN_OPTIONS="$common:detect_leaks=1:check_initialization_order=1:strict_init_order=1:new_delete_type_mismatch=0"
export UBSAN_OPTIONS="$common:print_stacktrace=1"
export LSAN_OPTIONS="suppressions=$root/tests/sanitize.supp:print_suppressions=0"
# These binaries run about 5x slower than the Release build's (one default `railsan run` episode,
# eight learning agents over DDS: 40 s against 8.5 s on a 2-core host): the tests' limits for
# waiting on a process or a log line scale by this (tests/time_scale.h); their bounds on measured
# times do not.
export RAILSAN_TEST_TIME_SCALE="${RAILSAN_TEST_TIME_SCALE:-5}"

# First the sanitizers themselves: each deliberate fault of tests/sanitize_canary.cpp must end its
# process with status 86 and leave its report in a file, or an empty report folder proves nothing.
canary_check() {
  local mode=$1 expect=$2 rc=0
  "$build/bin/sanitize_canary" "$mode" >/dev/null 2>&1 || rc=$?
  local files=("$reports"/report.sanitize_canary.*)
  if ((rc != 86)) || ((${#files[@]} != 1)) || ! grep -q "$expect" "${files[0]}"; then
    echo "sanitize: FAILED: the '$mode' canary exited $rc and left ${#files[@]} report file(s) without '$expect';" \
      "the sanitizers would not report a fault in the tests either" >&2
    exit 1
  fi
  rm -f "${files[@]}"
}
shopt -s nullglob
canary_check heap-overflow "heap-buffer-overflow"
canary_check undefined "signed integer overflow"
canary_check leak "detected memory leaks"
shopt -u nullglob
echo "sanitize: the canaries' heap overflow, signed overflow and leak were each reported to a file"

# The multi-process tests run under the sanitizers by default (docs/sanitizers.md): one per path
# through the processes' code that the in-process tests do not take, hostile input first. The
# others are timing tests (leases, late joiners, paced ticks) that ASan's 5x slowdown turns into
# waits of minutes and flaky failures, not findings; the Release stage runs them all, and --all
# runs them here too.
process_sample=(
  'DdsRuntime\.LearningAgentsOverDdsEqualTheInProcessRunToo'                   # server + learning agents over DDS
  'DdsRuntime\.HostileMessagesAreRejectedCountedAndTheRunGoesOn'               # every hostile sample kind
  'DdsRuntime\.AKilledServerResumesItsRunFromThePersistedStateWithNothingLostOrDoubled'  # resume
  'Rogue\.FreeTextInAHelloIsRefusedAndNeverReachesTheRunFolder'                # a participant of its own
  'Rogue\.AFloodOfActionsIsAccountedForSampleBySample'
  'Rogue\.InstanceExhaustionOfTheServersReadersDoesNotStopTheFleet'
  'WifiE2e\.HostileClusterSamplesAreDroppedAndCounted'                         # railsan-wifi into the server
  'Train\.ResumingFromCheckpointsEqualsTrainingWithoutAStop'                   # railsan train, checkpoints
  'Train\.AnAgentStartedByHandOnACorruptCheckpointStopsWithTheReasonAndTheRunGoesOn'
  'Dashboard\.BadClientsChangeNothingInTheRunAndTheDashboardKeepsAnswering'    # railsan-dashboard, bad clients
  'RailsanWifi\.'                                                              # railsan-wifi alone
  'Ros2Bridge\.ARosSubscriberGetsTheMapHeatmapRobotsAndGoalsOfARunAsTheRunFolderHasThem'  # --ros2: the ROS 2 bridge
)
security_sample=(
  'Security\.AnAgentsPermissionsAllowOnlyItsOwnPartitionAndTopics'
  'Security\.BrokenOrTamperedFilesAreRefusedAtStartWithTheFileNamed'
)
join() { local IFS='|'; echo "^($*)"; }

# The railsan Python module's suite (ctest label `python`): the module links GCC's shared runtimes
# (python/CMakeLists.txt), which tests/python/run.sh preloads into python3, ASan's first. Exported
# for every ctest run below, so that a Python test picked by hand (-R Python) gets it too.
RAILSAN_SANITIZE_PRELOAD="$("${CXX:-g++}" -print-file-name=libasan.so):$("${CXX:-g++}" -print-file-name=libubsan.so)"
export RAILSAN_SANITIZE_PRELOAD
python_suite() { ctest --test-dir "$build" --output-on-failure -j2 -L '^python$'; }

status=0
all=0
if [[ "${1:-}" == --all ]]; then
  all=1
  shift
fi
if (($# > 0)); then
  # Tests chosen by hand: one ctest run, with complete allocation stacks for every process.
  ASAN_OPTIONS="$ASAN_OPTIONS:fast_unwind_on_malloc=0" ctest --test-dir "$build" --output-on-failure -j2 "$@" || status=$?
elif ((all == 0)); then
  ctest --test-dir "$build" --output-on-failure -j2 -L '^unit$' || status=$?
  python_suite || status=$?
  ctest --test-dir "$build" --output-on-failure -j2 -R "$(join "${process_sample[@]}")" || status=$?
  # The Security.* ones with complete allocation stacks, as below.
  ASAN_OPTIONS="$ASAN_OPTIONS:fast_unwind_on_malloc=0" ctest --test-dir "$build" --output-on-failure -j2 \
    -R "$(join "${security_sample[@]}")" || status=$?
else
  # Every test. The Security.* tests run apart with complete allocation stacks (about twice as
  # slow): tests/sanitize.supp recognises Fast DDS's leaked certificates by a frame that the fast
  # frame-pointer unwinder cannot reach through libcrypto.
  ctest --test-dir "$build" --output-on-failure -j2 -E '^(Security|Python)\.' || status=$?
  python_suite || status=$?
  ASAN_OPTIONS="$ASAN_OPTIONS:fast_unwind_on_malloc=0" ctest --test-dir "$build" --output-on-failure -j2 -R '^Security\.' ||
    status=$?
fi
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
