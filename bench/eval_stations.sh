#!/usr/bin/env bash
# A trained team against greedy robots on the same held-out episodes (run seed 1000003) of each
# station given, over the real processes: how well a team does on stations it has not seen.
#   bench/eval_stations.sh TEAM [EPISODES] [MAPS...]
#     (defaults: 20 episodes; maps/generated/heldout-{1,2,3}.yaml and maps/termini/termini.yaml)
# The team's size comes from its team.json. One row per station: both policies' mean steps to 98%
# (timeouts count as the episode's limit, 400) with the 95% interval of the mean, their ratio, and
# the mean clean fraction at the end (what tells them apart where neither reaches 98%).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
railsan="$here/build/bin/railsan"
[[ $# -ge 1 ]] || { echo "usage: bench/eval_stations.sh TEAM [EPISODES] [MAPS...]" >&2; exit 2; }
team=$(cd "$1" && pwd)
episodes=${2:-20}
shift $(( $# >= 2 ? 2 : 1 ))
maps=("$@")
[[ ${#maps[@]} -gt 0 ]] || maps=("$here"/maps/generated/heldout-{1,2,3}.yaml "$here/maps/termini/termini.yaml")
[[ -f "$team/team.json" ]] || { echo "eval_stations: $team has no team.json" >&2; exit 2; }
robots=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["robots"])' "$team/team.json")
seed=1000003
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

echo "team $team ($robots robots), $episodes episodes per station, run seed $seed"
echo "| station | dqn: reached 98% | dqn: mean steps (95% CI) | greedy: reached 98% | greedy: mean steps (95% CI) | dqn / greedy | clean at the end, dqn / greedy |"
echo "|---|---|---|---|---|---|---|"
for map in "${maps[@]}"; do
  name=$(basename "$map" .yaml)
  "$railsan" eval --map "$map" --robots "$robots" --team "$team" --episodes "$episodes" --seed "$seed" --no-progress \
    --log-level warn --out "$work/dqn-$name"
  "$railsan" run --map "$map" --robots "$robots" --policy greedy --episodes "$episodes" --seed "$seed" --frame-every 0 \
    --no-progress --log-level warn --out "$work/greedy-$name"
  python3 - "$name" "$work/dqn-$name" "$work/greedy-$name" <<'PY'
import json, sys
name, dqn, greedy = sys.argv[1:4]
def of(run):
    a = json.load(open(f"{run}/summary.json"))["aggregate"]
    s = a["steps"]
    ci = s["ci95"] if isinstance(s["ci95"], (int, float)) else 0.0
    return a["reached_goal"], s["n"], s["mean"], ci, a["clean_fraction"]["mean"]
d, g = of(dqn), of(greedy)
print(f"| {name} | {d[0]}/{d[1]} | {d[2]:.1f} ± {d[3]:.1f} | {g[0]}/{g[1]} | {g[2]:.1f} ± {g[3]:.1f} | "
      f"{d[2] / g[2]:.2f} | {d[4]:.3f} / {g[4]:.3f} |")
PY
done
