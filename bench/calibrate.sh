#!/usr/bin/env bash
# Calibration table of the simulation defaults (docs/simulation.md): for each team, how many
# episodes reach the goal (98% clean) within 400 steps, mean steps and the final clean fraction.
#   bench/calibrate.sh [EPISODES] [--set key=value ...]
# Runs the real `railsan run` (in-process simulation) on the default station, seed 1.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
railsan="$here/build/bin/railsan"
episodes=${1:-30}
shift || true
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

echo "| team | policy | reached 98% | mean steps | mean clean fraction at the end | mean priority left |"
echo "|---|---|---|---|---|---|"
for spec in 0:greedy 2:greedy 4:greedy 6:greedy 8:greedy 2:random 8:random; do
  robots=${spec%%:*} policy=${spec##*:}
  "$railsan" run --robots "$robots" --policy "$policy" --episodes "$episodes" --seed 1 --frame-every 0 \
    --no-progress --log-level warn --out "$work/$spec" "$@"
  python3 - "$work/$spec/summary.json" "$robots" "$policy" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
a = s["aggregate"]
policy = "-" if sys.argv[2] == "0" else sys.argv[3]
print(f"| {sys.argv[2]} | {policy} | {a['reached_goal']}/{a['steps']['n']} | {a['steps']['mean']:.0f} ± {a['steps']['std']:.0f} "
      f"| {a['clean_fraction']['mean']:.3f} | {a['priority_left']['mean']:.0f} |")
PY
done
