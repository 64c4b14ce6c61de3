#!/usr/bin/env bash
# Runs the training jobs of a plan file one after the other, resuming any that were interrupted and
# skipping those whose model file already exists. Run at most one instance per core.
#
# Plan lines (blank lines and # comments ignored):
#   <out.safetensors> <arch> <dataset> <pred_len> <seed> <qtc_threshold> <iterations> [extra train flags...]
# Usage: scripts/train-plan.sh PLAN [path/to/neurosym-train]
set -euo pipefail
plan="$1"
bin="${2:-target/release/neurosym-train}"
export RAYON_NUM_THREADS=1
while read -r out arch dataset pred seed q iters extra; do
  [[ -z "${out:-}" || "$out" == \#* ]] && continue
  if [[ -f "$out" ]]; then
    echo "skip $out (done)"
    continue
  fi
  resume=()
  [[ -f "$out.run/checkpoint.safetensors" ]] && resume=(--resume)
  echo "$(date -u +%FT%TZ) train $out ${resume[*]}"
  # shellcheck disable=SC2086
  "$bin" train --arch "$arch" --dataset "$dataset" --pred-len "$pred" --seed "$seed" \
    --qtc-threshold "$q" --iterations "$iters" --out "$out" --quiet ${extra:-} "${resume[@]}"
done < "$plan"
