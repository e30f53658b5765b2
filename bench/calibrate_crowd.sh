#!/usr/bin/env bash
# Calibration table of case study 2's moving crowd (docs/simulation.md): for each crowd size and
# team, the clean fraction and the priority left after 90 steps and at the end (400), mean ± std
# over the episodes.
#   bench/calibrate_crowd.sh [EPISODES] [--set key=value ...]
# Runs the real `railsan run` (in-process simulation) on the default station, seed 1, with
# crowd.moving=true and clusters.count = 100, 400, 700.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
railsan="$here/build/bin/railsan"
episodes=${1:-5}
shift || true
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

echo "| clusters | team | policy | clean after 90 steps | priority after 90 | clean at the end | priority left at the end |"
echo "|---|---|---|---|---|---|---|"
for clusters in 100 400 700; do
  for spec in 0:greedy 2:greedy 8:greedy 8:planner 8:random; do
    robots=${spec%%:*} policy=${spec##*:}
    out="$work/$clusters-$spec"
    "$railsan" run --runtime in-process --robots "$robots" --policy "$policy" --episodes "$episodes" --seed 1 \
      --frame-every 0 --no-progress --log-level warn --out "$out" \
      --set crowd.moving=true --set "clusters.count=$clusters" "$@"
    python3 - "$out/timeline.csv" "$clusters" "$robots" "$policy" <<'PY'
import csv, statistics as st, sys
rows = list(csv.DictReader(open(sys.argv[1])))
def at(step):
    # Each episode's row at `step`, or its last row when it ended earlier.
    by = {}
    for r in rows:
        if int(r["step"]) <= step: by[r["episode"]] = r
    return list(by.values())
def fmt(vals, digits):
    sd = st.stdev(vals) if len(vals) > 1 else 0.0
    return f"{st.mean(vals):.{digits}f} ± {sd:.{digits}f}"
r90, end = at(90), at(10**9)
policy = "-" if sys.argv[3] == "0" else sys.argv[4]
print(f"| {sys.argv[2]} | {sys.argv[3]} | {policy} "
      f"| {fmt([float(r['clean_fraction']) for r in r90], 3)} | {fmt([float(r['priority_left']) for r in r90], 0)} "
      f"| {fmt([float(r['clean_fraction']) for r in end], 3)} | {fmt([float(r['priority_left']) for r in end], 0)} |")
PY
  done
done
