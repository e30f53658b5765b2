#!/usr/bin/env bash
# The test suites that cross DDS, run beside other Fast DDS software on this host, as on a developer's
# machine or a robot running ROS 2 (issue 16): another `railsan run` on its own domain, looping, and
# a plain Fast DDS participant (fast-discovery-server, Fast DDS's default transports) that is killed
# with SIGKILL and restarted every few seconds, so that foreign segments appear, are held and are
# orphaned in /dev/shm while the tests run. The tests must check and clean only what their own
# processes leave, and their runs must not be disturbed.
#
#   tests/beside_dds.sh [BUILD_DIR] [CTEST_REGEX] [CTEST_JOBS]
#   (defaults: build, 'Dds|Cli|Wifi|Security|Train|Shm', 2)
#
# At the end it removes what its own foreign processes left (and only that), and fails if the suites
# failed or if the looping run did not stay up.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
filter=${2:-'Dds|Cli|Wifi|Security|Train|Shm'}
jobs=${3:-2}
bin="$build/bin"
for b in railsan railsan-server railsan-agent; do
  [[ -x "$bin/$b" ]] || { echo "beside_dds: $bin/$b is missing; build first (deploy/build.sh)" >&2; exit 2; }
done
tmp=$(mktemp -d /tmp/railsan-beside.XXXXXX)
start=$(date +%s)

# Files in /dev/shm that process $1 holds (lock files open, segments mapped), one per line.
held_by() {
  { ls -l "/proc/$1/fd" 2>/dev/null | sed -n 's|.* -> /dev/shm/||p'
    sed -n 's|.* /dev/shm/||p' "/proc/$1/maps" 2>/dev/null; } | sed 's/ (deleted)$//' | sort -u
}
# Removes the families (segment, port: its _el, _sl and semaphore) of the files listed in $1 that no
# live process holds any more (lock files unlocked): what its killed participants left, nothing else.
remove_orphans() {
  sed -E 's/^sem\.//; s/_mutex$//; s/_(el|sl)$//' "$1" | sort -u | while read -r f; do
    held=0
    for lock in "/dev/shm/${f}_el" "/dev/shm/${f}_sl"; do
      [[ -e "$lock" ]] && ! flock -n -x "$lock" true && held=1
    done
    (( held )) || rm -f "/dev/shm/$f" "/dev/shm/${f}_el" "/dev/shm/${f}_sl" "/dev/shm/sem.${f}_mutex"
  done
}

: >"$tmp/run.restarts"
# 1. Another railsan run on a domain of its own (railsan run picks a free one), restarted if it ends.
( while [[ ! -e "$tmp/stop" ]]; do
    "$bin/railsan" run --robots 2 --policy greedy --episodes 1000 --frame-every 0 --no-progress --log-level warn \
      --out "$tmp/run" --force 2>>"$tmp/run.err" &
    echo $! >"$tmp/run.pid"
    wait "$!" || true
    [[ -e "$tmp/stop" ]] || echo "ended at $(date +%s)" >>"$tmp/run.restarts"
  done ) &
looping=$!

# 2. A plain Fast DDS participant, killed and restarted every 3 s: it leaves orphans behind.
: >"$tmp/foreign-files"
( while [[ ! -e "$tmp/stop" ]]; do
    /usr/bin/fast-discovery-server -i 0 -l 127.0.0.1 -p 12100 >/dev/null 2>&1 &
    p=$!
    sleep 3
    held_by "$p" >>"$tmp/foreign-files"
    kill -KILL "$p" 2>/dev/null || true
    wait "$p" 2>/dev/null || true
  done ) &
churn=$!

stop_foreign() {
  touch "$tmp/stop"
  [[ -s "$tmp/run.pid" ]] && kill -INT "$(cat "$tmp/run.pid")" 2>/dev/null  # stops its server and agents
  wait "$looping" "$churn" 2>/dev/null || true
  remove_orphans "$tmp/foreign-files"
}
trap 'stop_foreign; rm -rf "$tmp"' EXIT

# The looping run is up once its first episode is on disk.
for _ in $(seq 300); do [[ -s "$tmp/run/episodes.csv" ]] && break; sleep 0.1; done
[[ -s "$tmp/run/episodes.csv" ]] || { echo "beside_dds: the looping railsan run did not start:" >&2; cat "$tmp/run.err" >&2; exit 1; }
echo "beside_dds: beside a looping railsan run and a fast-discovery-server killed every 3 s; ctest -R '$filter' -j$jobs"

status=0
ctest --test-dir "$build" -R "$filter" --output-on-failure -j"$jobs" || status=$?

episodes=$(( $(wc -l <"$tmp/run/episodes.csv") - 1 ))
restarts=$(wc -l <"$tmp/run.restarts")
echo "beside_dds: the looping run played $episodes episode(s) meanwhile, restarted $restarts time(s);" \
     "$(date +%s | awk -v s="$start" '{print $1 - s}') s in all"
if grep -q '\[error\]' "$tmp/run.err"; then
  echo "beside_dds: the looping run reported errors:" >&2
  grep '\[error\]' "$tmp/run.err" | head -5 >&2
  status=1
fi
exit "$status"
