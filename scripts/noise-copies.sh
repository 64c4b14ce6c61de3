#!/usr/bin/env bash
# Copies of trained runs that sample with another noise scale σ (the generator's z times σ;
# `neurosym-train tune-noise --candidates σ`, docs/training.md "Sampling temperature"), for the
# σ grid on val (scripts/ood-select.py) and the held-out rows at the chosen σ
# (scripts/ood-table.py). Each copy is runs/noise/<run>-s<σ>.safetensors; one that exists is kept.
# The dataset of tune-noise's own val score is the run's name up to the first `_` (`all` or the
# held-out scene). runs/noise/ is not tracked: this script re-creates it.
#
# With `--draws sobol` first, the copies also draw their noise as a scrambled Sobol set
# (`tune-noise --draws sobol`) and are named <run>-s<σ>-sobol.safetensors.
#
# Usage: scripts/noise-copies.sh [--draws iid|sobol] "σ [σ...]" RUN... [-- path/to/neurosym-train]
#   RUN: a model file's name under runs/ood/ without .safetensors, e.g. all_12_l2_nogate_c4_8000_s1
# Example (session 18's grid): scripts/noise-copies.sh "0.5 0.6 0.75 0.85" all_12_l2_nogate_c4_8000_s{0,1}
set -euo pipefail
draws=iid
if [[ "$1" == --draws ]]; then
  draws="$2"
  shift 2
fi
suffix=""
[[ "$draws" == iid ]] || suffix="-$draws"
sigmas="$1"
shift
runs=()
bin=target/release/neurosym-train
while [[ $# -gt 0 ]]; do
  if [[ "$1" == -- ]]; then
    bin="$2"
    break
  fi
  runs+=("$1")
  shift
done
mkdir -p runs/noise
for run in "${runs[@]}"; do
  for s in $sigmas; do
    out="runs/noise/$run-s$s$suffix.safetensors"
    [[ -f "$out" ]] && continue
    "$bin" tune-noise --model "runs/ood/$run.safetensors" --dataset "${run%%_*}" --out "$out" \
      --candidates "$s" --draws "$draws"
  done
done
