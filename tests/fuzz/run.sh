#!/usr/bin/env bash
# Fuzzes every parser of untrusted input (docs/fuzzing.md).
#   tests/fuzz/run.sh [SECONDS_PER_TARGET]      build, replay the corpus, fuzz each target (default 10 s)
#   tests/fuzz/run.sh --merge [SECONDS]         the same, then minimise what the runs found into the
#                                               committed corpus (tests/fuzz/corpus/<target>/)
#   tests/fuzz/run.sh --seeds                   rewrite the generated seeds (state files, DDS samples)
# Environment: FUZZ_TARGETS="map_yaml sim_config" to run only those; FUZZ_BUILD_DIR (build-fuzz).
# Builds with clang-14 into build-fuzz/ (AddressSanitizer, UndefinedBehaviorSanitizer, libFuzzer),
# then, for each target: replays its committed corpus once as a regression (-runs=0), and fuzzes a
# copy of it (the repository is never written) for the given time. Any crash, sanitizer report,
# timeout or out-of-memory fails the script, naming the target and the input that did it.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
fuzz_dir="$root/tests/fuzz"
build="${FUZZ_BUILD_DIR:-$root/build-fuzz}"

merge=0
seeds=0
seconds=10
for arg in "$@"; do
  case "$arg" in
    --merge) merge=1 ;;
    --seeds) seeds=1 ;;
    -h|--help) sed -n '2,11p' "$0"; exit 0 ;;
    *[!0-9]*|'') echo "fuzz: unknown argument '$arg' (see --help)" >&2; exit 2 ;;
    *) seconds=$arg ;;
  esac
done

for tool in clang-14 clang++-14; do
  command -v "$tool" >/dev/null || { echo "fuzz: $tool not found; deploy/setup.sh installs it (clang-14, libclang-rt-14-dev)" >&2; exit 1; }
done

start=$(date +%s)
# -O1 with assertions (no NDEBUG): what sanitizers are usually run at.
CC=clang-14 CXX=clang++-14 cmake -S "$root" -B "$build" -G Ninja -DRAILSAN_FUZZ=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" -DRAILSAN_BUILD_TESTS=OFF -DRAILSAN_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$build" --target railsan_fuzzers -j "$(nproc)"
echo "fuzz: built in $(( $(date +%s) - start )) s"

if ((seeds)); then
  cmake --build "$build" --target fuzz_make_seeds -j "$(nproc)"
  "$build/bin/fuzz_make_seeds" "$fuzz_dir/corpus"
  echo "fuzz: seeds written to $fuzz_dir/corpus"
  exit 0
fi

targets=${FUZZ_TARGETS:-$(cd "$fuzz_dir/targets" && ls *.cpp | sed 's/\.cpp$//')}
work=$(mktemp -d "${TMPDIR:-/tmp}/railsan-fuzz.XXXXXX")
trap 'rm -rf "$work"' EXIT
# A sanitizer report is fatal and says where; the limits make a hang or a memory blow-up a failure too.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=0:abort_on_error=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
limits=(-timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=2048 -max_len=65536)

dict_of() {
  case "$1" in
    map_yaml|sim_config|station_file) echo "-dict=$fuzz_dir/dict/yaml.dict" ;;
    wifi_recording) echo "-dict=$fuzz_dir/dict/wifi.dict" ;;
    config_override) echo "-dict=$fuzz_dir/dict/config.dict" ;;
    team_file) echo "-dict=$fuzz_dir/dict/team.dict" ;;
  esac
}

failed=()
for t in $targets; do
  bin="$build/bin/fuzz_$t"
  corpus="$fuzz_dir/corpus/$t"
  log="$work/$t.log"
  [[ -x "$bin" ]] || { echo "fuzz: $t: no binary $bin" >&2; failed+=("$t"); continue; }
  mkdir -p "$work/$t/corpus" "$work/$t/artifacts"
  [[ -d "$corpus" ]] && cp -r "$corpus/." "$work/$t/corpus/"
  # 1. Regression: every committed input once (a fixed bug stays fixed).
  if ! (cd "$work/$t" && "$bin" "${limits[@]}" -runs=0 "$work/$t/corpus" >"$log" 2>&1); then
    echo "fuzz: FAILED $t: an input of tests/fuzz/corpus/$t crashes (regression); log:" >&2
    tail -n 60 "$log" >&2
    failed+=("$t")
    continue
  fi
  # 2. Fuzzing, for the given time, on the copy. Crashes go to artifacts/.
  # shellcheck disable=SC2046
  if (cd "$work/$t" && "$bin" "${limits[@]}" $(dict_of "$t") -max_total_time="$seconds" -print_final_stats=1 \
        -artifact_prefix="$work/$t/artifacts/" "$work/$t/corpus" >"$log" 2>&1); then
    stats=$(grep -E '^stat::number_of_executed_units' "$log" | awk '{print $2}')
    cov=$(grep -E '#[0-9]+.*(DONE|INITED).*cov:' "$log" | tail -n1 | sed -E 's/.*cov: ([0-9]+).*/\1/')
    echo "fuzz: ok $t: ${stats:-?} runs in ${seconds} s, coverage ${cov:-?}"
  else
    crash=$(ls "$work/$t/artifacts/" 2>/dev/null | head -n1)
    keep="$build/crashes/$t"
    mkdir -p "$keep"
    [[ -n "$crash" ]] && cp "$work/$t/artifacts/$crash" "$keep/"
    cp "$log" "$keep/log.txt"
    echo "fuzz: FAILED $t: ${crash:+input $keep/$crash; }log $keep/log.txt" >&2
    grep -E 'ERROR: |SUMMARY: |runtime error|==[0-9]+==|deadly signal|uncaught|Test unit written' "$log" | head -n 20 >&2 || true
    [[ -n "$crash" ]] && echo "fuzz: reproduce with: $bin $keep/$crash" >&2
    failed+=("$t")
    continue
  fi
  # 3. Optionally, the inputs that add coverage go back into the committed corpus, minimised.
  if ((merge)); then
    mkdir -p "$corpus"
    (cd "$work/$t" && "$bin" "${limits[@]}" -merge=1 "$corpus" "$work/$t/corpus" >"$work/$t.merge.log" 2>&1) ||
      { echo "fuzz: $t: merge failed; see $work/$t.merge.log" >&2; failed+=("$t"); }
    echo "fuzz: merged $t: $(ls "$corpus" | wc -l) inputs, $(du -sk "$corpus" | cut -f1) KB"
  fi
done

echo "fuzz: $(wc -w <<<"$targets") target(s), ${seconds} s each, $(( $(date +%s) - start )) s in all"
if ((${#failed[@]})); then
  echo "fuzz: FAILED: ${failed[*]}" >&2
  exit 1
fi
echo "fuzz: all targets passed"
