#!/usr/bin/env bash
# One long training of a preset for a wall-clock budget, and its learning curve against time: a
# `railsan train` under `timeout -s INT` (SIGINT ends it cleanly: the agents save their checkpoints
# and team.json counts the episodes), with a line in DIR/progress.csv every 10 s (UTC seconds, the
# episodes finished so far), then 20 held-out greedy episodes of the team (seed 1000003, as
# `railsan eval` by default). bench/long_curve.py DIR... draws the curves of one or more such runs.
#   bench/long_train.sh PRESET SECONDS [ROBOTS] [DIR]   (defaults: 2 robots, DIR runs/long-PRESET-<ROBOTS>r)
# Resumable: run it again with the same DIR and the team goes on from its checkpoints for SECONDS
# more; each leg's run folder is DIR/train-<n>, and progress.csv goes on counting. DIR/cpu.txt has
# each leg's wall and CPU seconds (the server and agents included: the launcher waits for them).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
railsan="$here/build/bin/railsan"
[[ $# -ge 2 ]] || { echo "usage: bench/long_train.sh PRESET SECONDS [ROBOTS] [DIR]" >&2; exit 2; }
preset=$1 seconds=$2 robots=${3:-2}
dir=${4:-runs/long-$preset-${robots}r}
[[ "$seconds" =~ ^[0-9]+$ && "$seconds" -gt 0 ]] || { echo "long_train: SECONDS '$seconds' is not a positive whole number" >&2; exit 2; }
[[ "$robots" =~ ^[0-9]+$ && "$robots" -gt 0 ]] || { echo "long_train: ROBOTS '$robots' is not a positive whole number" >&2; exit 2; }
[[ -x "$railsan" ]] || { echo "long_train: $railsan is not built (./deploy/build.sh)" >&2; exit 2; }
mkdir -p "$dir"
dir=$(cd "$dir" && pwd)
leg=1
while [[ -e "$dir/train-$leg" ]]; do leg=$((leg + 1)); done
out="$dir/train-$leg"
before=0
for (( l = 1; l < leg; ++l )); do
  [[ -f "$dir/train-$l/episodes.csv" ]] && before=$((before + $(tail -n +2 "$dir/train-$l/episodes.csv" | wc -l)))
done
[[ -f "$dir/progress.csv" ]] || echo "utc_seconds,episodes,leg" > "$dir/progress.csv"

# The sampler: the rows of this leg's episodes.csv (written episode by episode) every 10 s.
sample() {
  local n=0
  [[ -f "$out/episodes.csv" ]] && n=$(($(wc -l < "$out/episodes.csv") - 1))
  ((n < 0)) && n=0
  echo "$(date +%s),$((before + n)),$leg" >> "$dir/progress.csv"
}
( while sleep 10; do sample; done ) &
sampler=$!
trap 'kill "$sampler" 2>/dev/null || true' EXIT
sample
start=$(date +%s)
/usr/bin/time -f "%e %U %S" -o "$dir/time-$leg.txt" \
  timeout -s INT "$seconds" "$railsan" train --robots "$robots" --dqn-preset "$preset" --team "$dir/team" \
  --episodes 1000000 --checkpoint-every 25 --no-progress --log-level warn --out "$out" || true
sample
# The last line: /usr/bin/time puts "Command exited with non-zero status N" before it (timeout's 124).
read -r wall user sys < <(tail -n 1 "$dir/time-$leg.txt") || true
echo "leg $leg: $(date -u -d "@$start" +%FT%TZ), wall ${wall:-?} s, CPU $(python3 -c "print(round(${user:-0} + ${sys:-0}, 1))") s" >> "$dir/cpu.txt"
kill "$sampler" 2>/dev/null || true

rm -rf "$dir/eval"
"$railsan" eval --robots "$robots" --dqn-preset "$preset" --team "$dir/team" --episodes 20 --no-progress \
  --log-level warn --out "$dir/eval"
python3 - "$dir" <<'PY'
import csv, json, sys
d = sys.argv[1]
rows = list(csv.DictReader(open(f"{d}/eval/episodes.csv")))
n = len(rows)
team = json.load(open(f"{d}/team/team.json"))
print(f"{team['preset']}, {team['robots']} robots, {team['episodes']} episodes trained: "
      f"{sum(int(r['reached_goal']) for r in rows)}/{n} reach 98%, mean steps {sum(int(r['steps']) for r in rows) / n:.1f}, "
      f"mean clean fraction {sum(float(r['clean_fraction']) for r in rows) / n:.3f}")
PY
