#!/usr/bin/env bash
# railsan's Eigen networks against PyTorch on this machine, one thread each: the paper network and
# the fast preset's, single-state inference and a batch-32 training step (median CPU time).
# Issue 4's goals: train step <= 0.6x PyTorch, inference <= 1 ms.
#   bench/torch_compare.sh [REPETITIONS]          (default 5)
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
OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 "$here/build/bin/railsan-bench-nn" --benchmark_repetitions="$reps" \
  --benchmark_report_aggregates_only=true --benchmark_format=json > "$work/railsan.json"
OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 /usr/bin/python3 "$here/bench/torch_nn.py" "$reps" > "$work/torch.json"
python3 - "$work/railsan.json" "$work/torch.json" "$blas" <<'PY'
import json, sys
ours = {b["run_name"]: b["cpu_time"] for b in json.load(open(sys.argv[1]))["benchmarks"] if b.get("aggregate_name") == "median"}
torch = json.load(open(sys.argv[2]))
print(f"PyTorch {torch['torch']}, {torch['threads']} thread, BLAS {sys.argv[3]}; median CPU ms")
print("| network | step | railsan | PyTorch | railsan / PyTorch |")
print("|---|---|---|---|---|")
for net, prefix in (("paper", "PaperNet"), ("fast", "FastNet")):
    for step, name, key in (("inference (1 state)", "Inference", "inference_ms"), ("train step (batch 32)", "TrainStep/32", "train_step_ms")):
        r, t = ours[prefix + name], torch[net][key]
        print(f"| {net} | {step} | {r:.3f} | {t:.3f} | {r / t:.2f} |")
PY
