#!/usr/bin/env bash
# Records seeded runs of every non-learning policy, in both runtimes, into OUT: the episodes.csv
# and steps.csv of each. Two recordings made by two builds must be identical file for file
# (`diff -r A B`): this is how a restructuring shows that it changed no behaviour.
#
#   tests/behaviour/record.sh [BIN_DIR] OUT      (BIN_DIR defaults to build/bin)
set -euo pipefail
if [[ $# -eq 1 ]]; then bin=build/bin; out=$1; elif [[ $# -eq 2 ]]; then bin=$1; out=$2;
else echo "usage: $0 [BIN_DIR] OUT" >&2; exit 2; fi
railsan=$bin/railsan
[[ -x $railsan ]] || { echo "$0: no railsan in $bin (build first)" >&2; exit 2; }
mkdir -p "$out"
scratch=$(mktemp -d); trap 'rm -rf "$scratch"' EXIT
domain=$(( 40 + RANDOM % 150 ))

record() {  # name, then the run's arguments
  local name=$1; shift
  "$railsan" run "$@" --out "$scratch/$name" --force --no-progress --log-level warn --domain "$domain" \
    > "$scratch/$name.log" 2>&1 || { echo "$0: run $name failed:" >&2; tail -20 "$scratch/$name.log" >&2; exit 1; }
  mkdir -p "$out/$name"
  cp "$scratch/$name/episodes.csv" "$scratch/$name/steps.csv" "$out/$name/"
  echo "recorded $name"
}

for policy in random greedy planner sweep; do
  for runtime in in-process dds; do
    record "$policy-2r-$runtime" --policy "$policy" --robots 2 --episodes 2 --seed 11 --runtime "$runtime"
    record "$policy-5r-$runtime" --policy "$policy" --robots 5 --episodes 1 --seed 4 --runtime "$runtime"
  done
done
for runtime in in-process dds; do
  record "planner-mixed-$runtime" --policy planner --robots 4 --footprints 2,2,1,1 --speeds 1,1,2,2 \
    --episodes 1 --seed 9 --runtime "$runtime"
  record "greedy-set-$runtime" --policy greedy --robots 3 --episodes 1 --seed 5 --runtime "$runtime" \
    --set spreading.period_steps=4 --set clusters.probability=0.05
done
record greedy-udp --policy greedy --robots 3 --episodes 1 --seed 6 --runtime dds --transport udp
