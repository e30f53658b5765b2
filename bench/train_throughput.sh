#!/usr/bin/env bash
# Training throughput: environment transitions (robot-steps) per second while every robot learns,
# in one process (railsan run --runtime in-process --policy dqn), distributed over DDS (the same
# run with --runtime dds: railsan-server and one railsan-agent per robot) and as `railsan train`
# runs it (distributed, with telemetry and checkpoints). Each command is timed by /usr/bin/time,
# whose user + system time covers the whole process tree; "per core" is transitions per CPU
# second. Fresh learners, the same seed for all three, so they play the same kind of episodes
# (the first episodes are mostly exploration; learning starts after learn_start transitions).
#   bench/train_throughput.sh [ROBOTS] [EPISODES] [PRESET] [REPEATS]   (defaults: 2 20 fast 3)
# With BREAKDOWN=1 (needs perf), it then records one in-process and one distributed run with
# `perf record` and prints where the CPU time goes, grouped by program and by part of the code.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
railsan="$here/build/bin/railsan"
robots=${1:-2} episodes=${2:-20} preset=${3:-fast} repeats=${4:-3}
[ -x "$railsan" ] || { echo "train_throughput: $railsan is not built (./deploy/build.sh)" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
quiet=(--no-progress --log-level warn --frame-every 0)
common=(--robots "$robots" --episodes "$episodes" --seed 11 --dqn-preset "$preset")

measure() {  # NAME FOLDER COMMAND...: appends "name wall cpu transitions" to $work/rows
  local name=$1 folder=$2
  shift 2
  /usr/bin/time -f "%e %U %S" -o "$work/time" "$@" >/dev/null
  python3 - "$name" "$work/time" "$folder/episodes.csv" "$robots" >> "$work/rows" <<'PY'
import csv, sys
name, timing, episodes, robots = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
wall, user, system = (float(x) for x in open(timing).read().split()[-3:])
steps = sum(int(r["steps"]) for r in csv.DictReader(open(episodes)))
print(name, wall, user + system, steps * robots)
PY
}

for i in $(seq "$repeats"); do
  measure in-process "$work/local-$i" "$railsan" run --runtime in-process --policy dqn "${common[@]}" "${quiet[@]}" \
    --out "$work/local-$i"
  measure distributed "$work/dds-$i" "$railsan" run --runtime dds --policy dqn "${common[@]}" "${quiet[@]}" \
    --out "$work/dds-$i"
  measure train "$work/train-$i" "$railsan" train "${common[@]}" "${quiet[@]}" --team "$work/team-$i" \
    --out "$work/train-$i"
done

python3 - "$work/rows" "$robots" "$episodes" "$preset" "$repeats" <<'PY'
import statistics, sys
rows, robots, episodes, preset, repeats = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4], sys.argv[5]
by = {}
for line in open(rows):
    name, wall, cpu, transitions = line.split()
    by.setdefault(name, []).append((float(wall), float(cpu), int(transitions)))
print(f"{robots} robots, preset {preset}, {episodes} episodes from fresh learners, median of {repeats} runs")
print("| runtime | transitions | wall s | CPU s | transitions / s | transitions / CPU s (per core) |")
print("|---|---|---|---|---|---|")
for name, runs in by.items():
    wall = statistics.median(r[0] for r in runs)
    cpu = statistics.median(r[1] for r in runs)
    rate = statistics.median(r[2] / r[0] for r in runs)
    per_core = statistics.median(r[2] / r[1] for r in runs)
    print(f"| {name} | {runs[0][2]} | {wall:.1f} | {cpu:.1f} | {rate:.0f} | {per_core:.0f} |")
PY

[ "${BREAKDOWN:-0}" = 1 ] || exit 0
command -v perf >/dev/null || { echo "train_throughput: perf is not installed; no breakdown" >&2; exit 2; }
for runtime in in-process dds; do
  perf record -q -F 499 -g -o "$work/perf-$runtime.data" -- "$railsan" run --runtime "$runtime" --policy dqn \
    "${common[@]}" "${quiet[@]}" --out "$work/perf-$runtime" >/dev/null 2>&1
  perf report -i "$work/perf-$runtime.data" --no-children --sort comm,dso,sym --stdio -q -g none 2>/dev/null \
    > "$work/report-$runtime.txt"
  python3 - "$runtime" "$work/report-$runtime.txt" <<'PY'
import re, sys
runtime, report = sys.argv[1], sys.argv[2]
# Parts of the code by symbol: the products, the rest of the network, the encoders and replay, the
# simulation, DDS and its serialisation, the kernel; the rest as "other".
parts = [("network products (gemm)", r"nn::gemm"),
         ("network, other (layers, Adam, loss)", r"nn::|Eigen"),
         ("encoding, replay, learner", r"dqn::"),
         ("simulation (spreading, cleaning, metrics)", r"sim::|cv::|opencv"),
         ("wire formats and DDS (map quantizing, serialisation)", r"eprosima|fastrtps|fastcdr|fastdds|protocol::|dds::"),
         ("kernel", r"\[k\]"),
         ("C library (memcpy, malloc, ...)", r"libc\.so|ld-linux")]
by_part, by_comm, total = {}, {}, 0.0
for line in open(report):
    m = re.match(r"\s*([\d.]+)%\s+(\S+)\s+(\S+)\s+(.*)", line)
    if not m:
        continue
    share, comm, dso, sym = float(m.group(1)), m.group(2), m.group(3), m.group(4)
    total += share
    by_comm[comm] = by_comm.get(comm, 0.0) + share
    text = f"{dso} {sym}"
    part = next((name for name, pattern in parts if re.search(pattern, text)), "other")
    by_part[part] = by_part.get(part, 0.0) + share
print(f"\n{runtime}: share of CPU samples (perf, {total:.0f}% listed)")
print("| part | share |")
print("|---|---|")
for name, share in sorted(by_part.items(), key=lambda kv: -kv[1]):
    print(f"| {name} | {share:.1f}% |")
print("| **by thread name** | |")
for name, share in sorted(by_comm.items(), key=lambda kv: -kv[1])[:8]:
    print(f"| {name} | {share:.1f}% |")
PY
done
