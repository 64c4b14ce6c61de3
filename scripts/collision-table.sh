#!/usr/bin/env bash
# Collision rate (docs/metrics.md) and ADE/FDE of the released SGAN-20V-20 generators and of the shipped
# NeuroSyM-SGAN seed-0 models (models/results: the 500-iteration comparison; models/results/recipe: the
# CV-residual recipe without and with speed-gated noise) on each leave-one-out test scene: scene protocol, best of 20,
# evaluation seed 0. One JSON line per (model, scene): ade, fde, cr (model), cr_gt (ground truth), n (windows
# with two or more agents). docs/results.md, "Collision rate", tabulates them.
# Usage: scripts/collision-table.sh [path/to/neurosym-train] > collisions.jsonl
set -euo pipefail
bin="${1:-target/release/neurosym-train}"
export RAYON_NUM_THREADS=1
for pred in 12 8; do
  for scene in eth hotel univ zara1 zara2; do
    for m in data/sgan-released/sgan-20v-20/${scene}_${pred}.safetensors \
      models/results/${scene}_${pred}_neurosym-sgan_s0.safetensors \
      models/results/recipe/${scene}_${pred}_neurosym-sgan_s0.safetensors \
      models/results/recipe/${scene}_${pred}_gate0.2_s0.safetensors; do
      "$bin" eval --model "$m" --dataset "$scene" --pred-len "$pred" --samples 20 --protocol scene --seed 0 \
        --format json | python3 -c "import json,sys; r=json.load(sys.stdin); s=r['scenes']['$scene']; \
c=r['collision']['scenes']['$scene']; print(json.dumps(dict(model='$m', scene='$scene', pred=$pred, ade=s['ade'], \
fde=s['fde'], cr=c['model'], cr_gt=c['ground_truth'], n=c['n_windows'])))"
    done
  done
done
