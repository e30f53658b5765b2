#!/usr/bin/env bash
# Regenerates docs/results.md: the paper's case studies and Figure 2 over the real processes
# (`railsan experiment case1|case2|figure2`), every policy on the held-out seed 1000003.
#   bench/results.sh [CASE1_EPISODES] [CASE2_EPISODES]        (defaults: 20 and 5)
# The experiment folders go to results/ (resumable: run the same command again after a stop);
# docs/results/ gets their tables, plots and per-episode CSV files, docs/results.md the tables.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
railsan="$here/build/bin/railsan"
case1=${1:-20}
case2=${2:-5}
cd "$here"
# The figures of docs/ are matplotlib's (tools/plot/railsan_plot.py): without it, stop rather than
# commit the OpenCV fallback's charts. RAILSAN_PLOT=opencv bench/results.sh overrides.
export RAILSAN_PLOT=${RAILSAN_PLOT:-matplotlib}
"$railsan" experiment case1 --episodes "$case1" --out results/case1 --log-level warn
"$railsan" experiment case2 --episodes "$case2" --out results/case2 --log-level warn
"$railsan" experiment figure2 --out results/figure2 --log-level warn
# A heterogeneous team (two big slow robots, two small fast ones) on case 1's episodes, against the
# baselines with the same bodies; its trained team is teams/hetero/termini-fast-4r.
"$railsan" experiment case1 --episodes "$case1" --robots 4 --footprints 2,2,1,1 --speeds 1,1,2,2 --teams teams/hetero \
  --out results/hetero --log-level warn

# The team sizes that have a crowd team, for the header ("2, 4 and 6").
crowd_sizes=$(ls -d teams/crowd/termini-fast-*r 2>/dev/null | sed 's/.*-fast-\([0-9]*\)r$/\1/' | sort -n | paste -sd, - |
  sed -e 's/,\([0-9]*\)$/ and \1/' -e 's/,/, /g')
docs="$here/docs/results"
mkdir -p "$docs"
{
  echo "# Results"
  echo
  echo "What railsan's robots do on the default station (Roma Termini, 100 × 172 cells), measured over the real"
  echo "railsan-server and railsan-agent processes, every policy on the same seeded episodes. Regenerate"
  echo "with \`bench/results.sh $case1 $case2\` (this copy: $(date -u +%Y-%m-%d), a 2-vCPU machine). From scratch the four"
  echo "experiments took 11 minutes there (case 1: 4.5, case 2: 5.5, Figure 2 and the mixed team: under 1);"
  echo "finished runs are kept, so a rerun after a change of code needs \`rm -r results/\` first."
  echo "The trained teams are the shipped ones (\`teams/termini-fast-<N>r\`; under moving crowds"
  echo "\`teams/crowd/termini-fast-<N>r\` where one ships, today for $crowd_sizes robots; and \`teams/hetero/termini-fast-4r\`"
  echo "for the mixed team; docs/learning.md; each experiment.json's dqn_teams names them). The baselines are"
  echo "described under each table. docs/results/notes.md (kept by the script) says what the figures mean."
  echo "The figures are drawn by \`tools/plot/railsan_plot.py\` (matplotlib) from the experiment folders' CSV files:"
  echo "error bars and bands are ±1 sd over the episodes (docs/run-folder.md, \"Figures\")."
  echo
  if [ -f "$docs/notes.md" ]; then cat "$docs/notes.md"; echo; fi
  for kind in case1 case2 figure2 hetero; do
    mkdir -p "$docs/$kind"
    cp "results/$kind/summary.md" "results/$kind/episodes.csv" "results/$kind/experiment.json" "$docs/$kind/"
    cp results/$kind/*.png "$docs/$kind/"
    # One heading level down, pictures relative to docs/; the mixed team gets its own title.
    title='s/^## Case study 1: scaling with robots/&/'
    [ "$kind" = hetero ] && title='s/^## Case study 1: scaling with robots/## A heterogeneous team (case study 1, mixed bodies)/'
    sed -e 's/^# /## /' -e "$title" -e "s|](\([a-z0-9_-]*\.png\))|](results/$kind/\1)|g" "results/$kind/summary.md"
    echo
    echo "Per-episode rows: [results/$kind/episodes.csv](results/$kind/episodes.csv)."
    echo
  done
} > "$here/docs/results.md.tmp"
mv "$here/docs/results.md.tmp" "$here/docs/results.md"
echo "results.sh: wrote docs/results.md and docs/results/"
