#!/usr/bin/env bash
# Trains one team over a mix of stations: ROUNDS rounds, each `railsan train` for EPISODES episodes
# on every station in turn, the team folder carried from one station to the next (the `fast`
# preset's egocentric input does not depend on the map's size). Resumable: the team folder keeps
# the episode count, and each run folder is kept under TEAM/../mix-runs/.
#   bench/train_mix.sh TEAM ROBOTS ROUNDS EPISODES [MAPS...]
#     (maps default: maps/generated/train-{1,2,3}.yaml and maps/termini/termini.yaml; never the
#      held-out stations)
# To fine-tune a shipped team instead of starting afresh, copy it first:
#   cp -r teams/termini-fast-4r runs/teams/mix-4r && bench/train_mix.sh runs/teams/mix-4r 4 10 10
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
railsan="$here/build/bin/railsan"
[[ $# -ge 4 ]] || { echo "usage: bench/train_mix.sh TEAM ROBOTS ROUNDS EPISODES [MAPS...]" >&2; exit 2; }
team=$1 robots=$2 rounds=$3 episodes=$4
shift 4
maps=("$@")
[[ ${#maps[@]} -gt 0 ]] || maps=("$here"/maps/generated/train-{1,2,3}.yaml "$here/maps/termini/termini.yaml")
for map in "${maps[@]}"; do
  case "$(basename "$map")" in heldout-*) echo "train_mix: $map is a held-out station; do not train on it" >&2; exit 2 ;; esac
  [[ -f "$map" ]] || { echo "train_mix: no map $map" >&2; exit 2; }
done
mkdir -p "$team"
runs="$(cd "$team/.." && pwd)/mix-runs/$(basename "$team")"
mkdir -p "$runs"
for (( r = 1; r <= rounds; ++r )); do
  for map in "${maps[@]}"; do
    name=$(basename "$map" .yaml)
    out="$runs/round$r-$name"
    if [[ -f "$out/mix-done" ]]; then continue; fi  # finished before an interruption
    rm -rf "$out"  # an interrupted one: its finished episodes are in the team already
    "$railsan" train --map "$map" --robots "$robots" --team "$team" --episodes "$episodes" --checkpoint-every 5 \
      --no-progress --log-level warn --out "$out"
    python3 - "$r" "$name" "$out" <<'PY'
import json, sys
a = json.load(open(f"{sys.argv[3]}/summary.json"))["aggregate"]
print(f"round {sys.argv[1]} {sys.argv[2]}: {a['reached_goal']}/{a['steps']['n']} reached 98%, "
      f"steps {a['steps']['mean']:.1f}, clean {a['clean_fraction']['mean']:.3f}", flush=True)
PY
    touch "$out/mix-done"
  done
done
