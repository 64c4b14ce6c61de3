#!/usr/bin/env bash
# Evaluates SGAN's 20 released generators (data/sgan-released) with neurosym-train eval:
# scene protocol, best of 20, seeds 0 1 2; prints one JSON line per (variant, scene, pred_len, seed).
# Usage: scripts/released-table.sh [path/to/neurosym-train]   (default target/release/neurosym-train)
set -euo pipefail
bin="${1:-target/release/neurosym-train}"
ref=data/sgan-released
export RAYON_NUM_THREADS=1
for variant in sgan-20v-20 sgan-20vp-20; do
  for scene in eth hotel univ zara1 zara2; do
    for pred in 8 12; do
      for seed in 0 1 2; do
        "$bin" eval --model "$ref/$variant/${scene}_${pred}.safetensors" --dataset "$scene" \
          --pred-len "$pred" --samples 20 --protocol scene --seed "$seed" --format json \
          | python3 -c "import json,sys; r=json.load(sys.stdin); s=r['scenes']['$scene']; print(json.dumps(dict(variant='$variant', scene='$scene', pred=$pred, seed=$seed, **s)))"
      done
    done
  done
done
