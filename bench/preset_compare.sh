#!/usr/bin/env bash
# The `fast` preset against `paper`: each trains a team for the same wall-clock budget on the
# default station, over the real processes, then both are evaluated greedily on the same held-out
# episodes (seed 1000003), with greedy robots as the yardstick.
#   bench/preset_compare.sh [SECONDS] [ROBOTS] [EPISODES]     (defaults: 800 s, 2 robots, 20 episodes)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
railsan="$here/build/bin/railsan"
seconds=${1:-800}
robots=${2:-2}
episodes=${3:-20}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

for preset in fast paper; do
  # SIGINT ends a training cleanly: the agents save their checkpoints and team.json is written.
  timeout -s INT "$seconds" "$railsan" train --robots "$robots" --dqn-preset "$preset" --team "$work/team-$preset" \
    --episodes 1000000 --checkpoint-every 2 --no-progress --log-level warn --out "$work/train-$preset" || true
  "$railsan" eval --robots "$robots" --dqn-preset "$preset" --team "$work/team-$preset" --episodes "$episodes" \
    --no-progress --log-level warn --out "$work/eval-$preset"
done
"$railsan" run --robots "$robots" --policy greedy --episodes "$episodes" --seed 1000003 --frame-every 0 --no-progress \
  --log-level warn --out "$work/eval-greedy"

echo "| policy | training | episodes trained | reached 98% | mean steps (timeouts as 400) | mean clean fraction |"
echo "|---|---|---|---|---|---|"
for p in fast paper greedy; do
  python3 - "$work" "$p" "$seconds" <<'PY'
import csv, json, os, sys
work, p, seconds = sys.argv[1:]
rows = list(csv.DictReader(open(f"{work}/eval-{p}/episodes.csv")))
n = len(rows)
trained = json.load(open(f"{work}/team-{p}/team.json"))["episodes"] if p != "greedy" else "-"
training = f"{seconds} s" if p != "greedy" else "-"
print(f"| {p} | {training} | {trained} | {sum(int(r['reached_goal']) for r in rows)}/{n} | "
      f"{sum(int(r['steps']) for r in rows) / n:.1f} | {sum(float(r['clean_fraction']) for r in rows) / n:.3f} |")
PY
done
