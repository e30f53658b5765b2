#!/usr/bin/env bash
# The same run in one process and distributed (railsan-server + one railsan-agent per robot over
# DDS shared memory): wall time of each, median of REPEATS, and the ratio. Same seed, so both play
# the same episodes (the tests check they are identical).
#   bench/distributed_overhead.sh [ROBOTS] [EPISODES] [REPEATS] [POLICY]   (defaults: 8 5 3 greedy)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
railsan="$here/build/bin/railsan"
robots=${1:-8} episodes=${2:-5} repeats=${3:-3} policy=${4:-greedy}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
run() {  # prints the wall seconds of one run
  local start end
  start=$(date +%s.%N)
  "$railsan" run --runtime "$1" --robots "$robots" --policy "$policy" --episodes "$episodes" --seed 1 \
    --frame-every 0 --no-progress --log-level warn --out "$work/$1-$2"
  end=$(date +%s.%N)
  python3 -c "print($end - $start)"
}
local_times=() dds_times=()
for i in $(seq "$repeats"); do
  local_times+=("$(run in-process "$i")")
  dds_times+=("$(run dds "$i")")
done
python3 - "${local_times[*]}" "${dds_times[*]}" "$robots" "$episodes" "$policy" <<'PY'
import statistics, sys
local = [float(x) for x in sys.argv[1].split()]
dds = [float(x) for x in sys.argv[2].split()]
ml, md = statistics.median(local), statistics.median(dds)
print(f"{sys.argv[3]} {sys.argv[5]} robots, {sys.argv[4]} episodes: in-process {ml:.2f} s, distributed {md:.2f} s "
      f"(median of {len(local)}), ratio {md / ml:.2f}")
PY
