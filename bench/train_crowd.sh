#!/usr/bin/env bash
# Trains one team under case study 2's moving crowds (crowd.moving=true), over a rotation of
# crowd sizes: ROUNDS rounds, each `railsan train` for EPISODES episodes at every cluster count in
# turn, the team folder carried from one to the next, so that one team serves every crowd size
# `railsan experiment case2` plays. Resumable: the team folder keeps the episode count, and each
# run folder is kept under TEAM/../crowd-runs/<team>/ with a marker once finished.
#   bench/train_crowd.sh TEAM ROBOTS ROUNDS EPISODES [CLUSTER_COUNTS...]   (counts default: 100 400 700)
# The run seed is 9001 (case 2's held-out episodes use 1000003), unless TRAIN_SEED says otherwise.
# To fine-tune a shipped team rather than start afresh, copy it first:
#   cp -r teams/termini-fast-4r runs/teams/crowd-4r && bench/train_crowd.sh runs/teams/crowd-4r 4 3 20
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
railsan="$here/build/bin/railsan"
[[ $# -ge 4 ]] || { echo "usage: bench/train_crowd.sh TEAM ROBOTS ROUNDS EPISODES [CLUSTER_COUNTS...]" >&2; exit 2; }
team=$1 robots=$2 rounds=$3 episodes=$4
shift 4
counts=("$@")
[[ ${#counts[@]} -gt 0 ]] || counts=(100 400 700)
for c in "${counts[@]}"; do
  [[ "$c" =~ ^[0-9]+$ ]] || { echo "train_crowd: cluster count '$c' is not a whole number" >&2; exit 2; }
done
[[ -x "$railsan" ]] || { echo "train_crowd: $railsan is not built (./deploy/build.sh)" >&2; exit 2; }
mkdir -p "$team"
runs="$(cd "$team/.." && pwd)/crowd-runs/$(basename "$team")"
mkdir -p "$runs"
for (( r = 1; r <= rounds; ++r )); do
  for c in "${counts[@]}"; do
    out="$runs/round$r-clusters$c"
    if [[ -f "$out/crowd-done" ]]; then continue; fi  # finished before an interruption
    rm -rf "$out"  # an interrupted one: its finished episodes are in the team already
    "$railsan" train --robots "$robots" --team "$team" --episodes "$episodes" --seed "${TRAIN_SEED:-9001}" \
      --set crowd.moving=true --set clusters.count="$c" --checkpoint-every 5 --no-progress --log-level warn \
      --out "$out" >/dev/null
    python3 - "$r" "$c" "$out" <<'PY'
import csv, statistics, sys
rows = list(csv.DictReader(open(f"{sys.argv[3]}/episodes.csv")))
left = [float(x["priority_left"]) for x in rows]
print(f"round {sys.argv[1]}, {sys.argv[2]} clusters: {len(rows)} episodes, priority left at the end "
      f"{statistics.fmean(left):.1f}", flush=True)
PY
    touch "$out/crowd-done"
  done
done
