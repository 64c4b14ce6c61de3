#!/usr/bin/env bash
# Evaluates every finished model of the fair comparison (runs/exp/<scene>_<pred>_<arch>_s<seed>.safetensors)
# and the CV baselines on the leave-one-out test splits: scene protocol, best of 20, evaluation seed 0
# (the same sampling for every model). Prints one JSON line per (model, scene); feed them to
# scripts/summarize-exp.py. Re-running it gives the same numbers.
# Usage: scripts/exp-table.sh [path/to/neurosym-train] > exp.jsonl
# PREDS="12" or PREDS="8" evaluates one horizon only (e.g. the two halves on two cores, then cat them
# in the order 12, 8 to get the same file as one run).
set -euo pipefail
bin="${1:-target/release/neurosym-train}"
export RAYON_NUM_THREADS=1
line() { # model-label arch scene pred seed json-on-stdin
  python3 -c "import json,sys; r=json.load(sys.stdin); s=r['scenes']['$3']; print(json.dumps(dict(model='$1', arch='$2', scene='$3', pred=$4, seed=$5, **s)))"
}
for pred in ${PREDS:-12 8}; do
  for scene in eth hotel univ zara1 zara2; do
    "$bin" eval --model cv --dataset "$scene" --pred-len "$pred" --samples 1 --format json | line cv cv "$scene" "$pred" 0
    # CV-S with Schöller's spread (25°, no speed spread), as in the table; eval's default is the tuned one.
    "$bin" eval --model cv --dataset "$scene" --pred-len "$pred" --samples 20 --protocol scene --seed 0 \
      --cv-angle-std 25 --cv-speed-std 0 --format json | line cv-s cv-s "$scene" "$pred" 0
    for f in runs/exp/"${scene}_${pred}"_*_s*.safetensors; do
      [[ -f "$f" ]] || continue
      stem=$(basename "$f" .safetensors)          # e.g. zara1_12_neurosym-sgan_s0
      arch=${stem#"${scene}_${pred}_"}; arch=${arch%_s*}
      seed=${stem##*_s}
      "$bin" eval --model "$f" --dataset "$scene" --pred-len "$pred" --samples 20 --protocol scene \
        --seed 0 --format json | line "$f" "$arch" "$scene" "$pred" "$seed"
    done
  done
done
