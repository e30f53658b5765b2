#!/usr/bin/env bash
# railsan's networks against PyTorch on this machine, one thread each: the paper network and
# the fast preset's, single-state inference, a batch-32 training step, and the whole DQN update a
# learner makes per training step (the target's forward on s', Double DQN's second forward for
# fast, the online forward and backward on s, Adam, the target sync), in CPU time. railsan's update
# is given twice: on batches already encoded, as PyTorch's is, and as DqnLearner::train_step runs
# it (sampling the replay and encoding both batches as well).
# Issue 4's goals: train step <= 0.6x PyTorch, inference <= 1 ms; issue 18's: the update <= 0.6x.
#   bench/torch_compare.sh [ROUNDS]          (default 5)
# PyTorch runs twice per round: as installed, and with glibc's allocator told to keep freed memory
# (GLIBC_TUNABLES, below). PyTorch's CPU tensors are allocated and freed at every step; on a VM
# that hands freed pages back to the host (this one) each fresh page then costs a fault, which
# can triple PyTorch's training step. railsan's step allocates the same sizes in the same order
# every time, which glibc serves from its heap: its time is the same either way (measured). The
# second anchor shows what PyTorch's arithmetic costs without the faults.
# Needs Debian's PyTorch for Debian's own /usr/bin/python3, with OpenBLAS (with the reference BLAS
# PyTorch is ~4x slower, an unfair anchor):  apt-get install python3-torch libopenblas0-openmp
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
reps=${1:-5}
if ! /usr/bin/python3 -c "import torch" 2>/dev/null; then
  echo "torch_compare: PyTorch is not installed; run: apt-get install python3-torch libopenblas0-openmp" >&2
  exit 2
fi
blas=$(readlink -f /etc/alternatives/libblas.so.3-x86_64-linux-gnu 2>/dev/null || echo unknown)
case "$blas" in
  *openblas*) ;;
  *) echo "torch_compare: warning: the system BLAS is $blas, not OpenBLAS; PyTorch will be slow" >&2 ;;
esac
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# Interleaved rounds, one railsan run then one PyTorch run each, so that a busy spell of the
# machine falls on both: the ratio is taken per round and its median reported.
keep=glibc.malloc.mmap_threshold=33554432:glibc.malloc.trim_threshold=4294967296
for round in $(seq "$reps"); do
  OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 "$here/build/bin/railsan-bench-nn" --benchmark_min_time=1 \
    --benchmark_format=json > "$work/railsan-$round.json"
  OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 /usr/bin/python3 "$here/bench/torch_nn.py" 1 > "$work/torch-$round.json"
  GLIBC_TUNABLES=$keep OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 /usr/bin/python3 "$here/bench/torch_nn.py" 1 \
    > "$work/torchkeep-$round.json"
done
python3 - "$work" "$reps" "$blas" <<'PY'
import json, statistics, sys
work, reps, blas = sys.argv[1], int(sys.argv[2]), sys.argv[3]
rows = {}
for r in range(1, reps + 1):
    ours = {b["run_name"]: b["cpu_time"] for b in json.load(open(f"{work}/railsan-{r}.json"))["benchmarks"]}
    torch = json.load(open(f"{work}/torch-{r}.json"))
    keep = json.load(open(f"{work}/torchkeep-{r}.json"))
    for net, prefix in (("paper", "PaperNet"), ("fast", "FastNet")):
        steps = [("inference (1 state)", "Inference", "inference_ms"),
                 ("train step (batch 32)", "TrainStep/32", "train_step_ms"),
                 ("whole update, batches encoded", "Update", "update_ms"),
                 ("whole update, learner (+ sampling, encoding)", "LearnerUpdate", "update_ms")]
        if prefix + "InferenceHalf" in ours:  # railsan acting without learning: half-precision dense weights
            steps.insert(1, ("inference, half-precision dense layer", "InferenceHalf", "inference_ms"))
        for step, name, key in steps:
            rows.setdefault((net, step), []).append((ours[prefix + name], torch[net][key], keep[net][key]))
print(f"PyTorch {torch['torch']}, {torch['threads']} thread, BLAS {blas}; CPU ms, medians of {reps} interleaved rounds")
print("| network | step | railsan | PyTorch | railsan / PyTorch: median of rounds (range) | fastest / fastest "
      "| PyTorch, memory kept | railsan / that: median (range) |")
print("|---|---|---|---|---|---|---|---|")
for (net, step), pairs in rows.items():
    r = statistics.median(p[0] for p in pairs)
    t = statistics.median(p[1] for p in pairs)
    ratios = sorted(p[0] / p[1] for p in pairs)
    best = min(p[0] for p in pairs) / min(p[1] for p in pairs)
    k = statistics.median(p[2] for p in pairs)
    kept = sorted(p[0] / p[2] for p in pairs)
    print(f"| {net} | {step} | {r:.3f} | {t:.3f} | {statistics.median(ratios):.2f} ({ratios[0]:.2f}-{ratios[-1]:.2f}) "
          f"| {best:.2f} | {k:.3f} | {statistics.median(kept):.2f} ({kept[0]:.2f}-{kept[-1]:.2f}) |")
PY
