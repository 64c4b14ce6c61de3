#!/usr/bin/env bash
# Ships the results table's seed-0 models: copies runs/exp/<scene>_<pred>_<arch>_s0.safetensors
# into models/results/ (a sub-folder: the server serves only models/*.safetensors), then checks
# every shipped file against the table's JSON lines: `neurosym-train eval` on it (scene protocol,
# best of 20, evaluation seed 0, as scripts/exp-table.sh) must give the same ADE/FDE/DE-STD/FDE-STD,
# bit for bit (the test src/train/tests/shipped_models.rs, which `cargo test` also runs).
# Usage: scripts/ship-results.sh TABLE.jsonl
#        scripts/ship-results.sh --check TABLE.jsonl   (check only, copy nothing)
set -euo pipefail
cd "$(dirname "$0")/.."
copy=1
if [[ "${1:-}" == --check ]]; then copy=0; shift; fi
table="$1"
mkdir -p models/results
if [[ $copy -eq 1 ]]; then
  for f in runs/exp/*_s0.safetensors; do
    cp "$f" "models/results/$(basename "$f").tmp"
    mv "models/results/$(basename "$f").tmp" "models/results/$(basename "$f")"
  done
fi
# The check is the trainer's test (src/train/tests/shipped_models.rs), pointed at TABLE.
NEUROSYM_RESULTS_TABLE="$(realpath "$table")" \
  cargo test --release --locked -p neurosym-train --test shipped_models -- --nocapture
