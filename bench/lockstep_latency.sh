#!/usr/bin/env bash
# Lockstep step round trip of the distributed runtime: from the server opening a step (publishing
# the frame) to the last agent's action arriving, as railsan-server measures it (summary.json,
# lockstep_round_trip_us). Random agents, so that the figure is the transport and not the policy.
# The wake-up floor of this host (railsan-bench-wake: a pipe ping-pong on one CPU and across two)
# is measured in the same run, first, so that the table can be read against it.
#   bench/lockstep_latency.sh [EPISODES] [TEAMS...]      (defaults: 3 episodes; teams 1 4 8 16)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
railsan="$here/build/bin/railsan"
episodes=${1:-3}
shift || true
teams=${*:-1 4 8 16}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

if [[ -x "$here/build/bin/railsan-bench-wake" ]]; then "$here/build/bin/railsan-bench-wake" 20000; echo; fi
echo "| agents | transport | steps | p50 µs | p90 µs | p99 µs |"
echo "|---|---|---|---|---|---|"
for n in $teams; do
  for transport in shm udp; do
    "$railsan" run --runtime dds --transport "$transport" --robots "$n" --policy random --episodes "$episodes" \
      --seed 1 --frame-every 0 --no-progress --log-level warn --out "$work/$n-$transport"
    python3 - "$work/$n-$transport/summary.json" "$n" "$transport" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))["lockstep_round_trip_us"]
print(f"| {sys.argv[2]} | {sys.argv[3]} | {s['n']} | {s['p50']:.0f} | {s['p90']:.0f} | {s['p99']:.0f} |")
PY
  done
done
