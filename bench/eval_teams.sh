#!/usr/bin/env bash
# The shipped trained teams (teams/<station>-fast-<N>r) against greedy and random robots on the same
# held-out episodes (run seed 1000003, which training never uses), over the real processes.
#   bench/eval_teams.sh [EPISODES] [TEAMS...]      (defaults: 20 episodes; teams 2 4 6 8)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
railsan="$here/build/bin/railsan"
episodes=${1:-20}
shift || true
teams=${*:-2 4 6 8}
seed=1000003
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

echo "| robots | policy | reached 98% | mean steps (timeouts as 400) | mean clean fraction | mean team reward |"
echo "|---|---|---|---|---|---|"
for n in $teams; do
  team="$here/teams/termini-fast-${n}r"
  "$railsan" eval --robots "$n" --team "$team" --episodes "$episodes" --seed "$seed" --no-progress --log-level warn \
    --out "$work/dqn-$n"
  for p in greedy random; do
    "$railsan" run --robots "$n" --policy "$p" --episodes "$episodes" --seed "$seed" --frame-every 0 --no-progress \
      --log-level warn --out "$work/$p-$n"
  done
  for p in dqn greedy random; do
    python3 - "$work/$p-$n/episodes.csv" "$n" "$p" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
n = len(rows)
reached = sum(int(r["reached_goal"]) for r in rows)
steps = sum(int(r["steps"]) for r in rows) / n
clean = sum(float(r["clean_fraction"]) for r in rows) / n
reward = sum(float(r["total_reward"]) for r in rows) / n
print(f"| {sys.argv[2]} | {sys.argv[3]} | {reached}/{n} | {steps:.1f} | {clean:.3f} | {reward:.1f} |")
PY
  done
done
