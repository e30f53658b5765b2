#!/usr/bin/env bash
# The stronger learners' ablation: each DQN variant trains a team for a fixed number of episodes
# from each of several training seeds (over the real processes, one training at a time), then
# every team is evaluated greedily on the same held-out episodes (seed 1000003), with greedy
# robots on those episodes as the yardstick. One table row per variant: the held-out mean steps
# (timeouts count as the step limit) as mean ± sample std over the training seeds, their range,
# and the ratio to greedy's mean steps.
#   bench/ablate.sh [EPISODES] [SEEDS] [ROBOTS] [EVAL_EPISODES] [VARIANT...]
#   defaults: 200 training episodes, 3 seeds (1, 2, 3), 2 robots, 20 held-out episodes, and the
#   variants fast fast-nstep fast-per fast-dueling fast-plus.
# ABLATE_DIR=dir keeps the teams and runs there (and reuses a finished team on a second call);
# otherwise they go to a temporary folder, removed at the end. Extra arguments for every railsan
# call (e.g. --map or --set) can be given in RAILSAN_ARGS.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
railsan="$here/build/bin/railsan"
episodes=${1:-200}
seeds=${2:-3}
robots=${3:-2}
eval_episodes=${4:-20}
shift $(( $# < 4 ? $# : 4 ))
variants=("$@")
[ ${#variants[@]} -gt 0 ] || variants=(fast fast-nstep fast-per fast-dueling fast-plus)
read -r -a extra <<< "${RAILSAN_ARGS:-}"
if [ -n "${ABLATE_DIR:-}" ]; then
  work=$ABLATE_DIR
  mkdir -p "$work"
else
  work=$(mktemp -d)
  trap 'rm -rf "$work"' EXIT
fi
quiet=(--no-progress --log-level warn)

# A run is finished when its episodes.csv holds every episode (it is written as they end, so an
# interrupted run leaves a shorter one, which is run again).
finished() {  # RUN_FOLDER EPISODES
  [ -f "$1/episodes.csv" ] && [ "$(( $(wc -l < "$1/episodes.csv") - 1 ))" -eq "$2" ]
}

for variant in "${variants[@]}"; do
  for seed in $(seq 1 "$seeds"); do
    team="$work/team-$variant-s$seed"
    if ! finished "$work/eval-$variant-s$seed" "$eval_episodes"; then
      rm -rf "$team" "$work/train-$variant-s$seed" "$work/eval-$variant-s$seed"
      echo "ablate: $variant, training seed $seed: $episodes episodes" >&2
      "$railsan" train --robots "$robots" --dqn-preset "$variant" --team "$team" --seed "$seed" \
        --episodes "$episodes" "${quiet[@]}" "${extra[@]}" --out "$work/train-$variant-s$seed" >/dev/null
      "$railsan" eval --robots "$robots" --dqn-preset "$variant" --team "$team" --episodes "$eval_episodes" \
        "${quiet[@]}" "${extra[@]}" --out "$work/eval-$variant-s$seed" >/dev/null
    fi
  done
done
if ! finished "$work/eval-greedy" "$eval_episodes"; then
  rm -rf "$work/eval-greedy"
  "$railsan" run --robots "$robots" --policy greedy --episodes "$eval_episodes" --seed 1000003 --frame-every 0 \
    "${quiet[@]}" "${extra[@]}" --out "$work/eval-greedy" >/dev/null
fi

python3 - "$work" "$seeds" "$episodes" "$robots" "${variants[@]}" <<'PY'
import csv, statistics, sys
work, seeds, episodes, robots, *variants = sys.argv[1:]

def mean_steps(run):
    rows = list(csv.DictReader(open(f"{work}/{run}/episodes.csv")))
    return sum(int(r["steps"]) for r in rows) / len(rows), sum(int(r["reached_goal"]) for r in rows), len(rows)

def last_training(run, n=20):
    rows = list(csv.DictReader(open(f"{work}/{run}/episodes.csv")))[-n:]
    return sum(int(r["steps"]) for r in rows) / len(rows)

greedy, greedy_goal, n = mean_steps("eval-greedy")
print(f"{robots} robots, {episodes} training episodes per team, {n} held-out episodes (seed 1000003)")
print("| variant | training seeds | held-out mean steps, mean ± std over seeds | each seed | × greedy | reached 98% "
      "| last 20 training episodes, mean steps |")
print("|---|---|---|---|---|---|---|")
for v in variants:
    runs = [mean_steps(f"eval-{v}-s{s}") for s in range(1, int(seeds) + 1)]
    steps = [r[0] for r in runs]
    mean = statistics.fmean(steps)
    spread = f"{mean:.1f} ± {statistics.stdev(steps):.1f}" if len(steps) > 1 else f"{mean:.1f} (one seed: no spread)"
    training = statistics.fmean(last_training(f"train-{v}-s{s}") for s in range(1, int(seeds) + 1))
    print(f"| {v} | {len(steps)} | {spread} | {', '.join(f'{x:.1f}' for x in steps)} | "
          f"{mean / greedy:.3f} | {sum(r[1] for r in runs)}/{sum(r[2] for r in runs)} | {training:.1f} |")
print(f"| greedy | - | {greedy:.1f} | - | 1.000 | {greedy_goal}/{n} | - |")
PY
