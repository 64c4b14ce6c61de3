#!/usr/bin/env bash
# Evaluates CV and every finished DA-RNN model of a run directory (default runs/darnn-recipe/final,
# files h<H>_<config>_s<seed>.safetensors) on the JRDB café val and test splits and prints one JSON
# line per (model, H): eval's report plus config and seed. Feed them to scripts/summarize-darnn.py.
# Re-running it gives the same numbers (the evaluation is deterministic).
# Usage: scripts/darnn-table.sh [run-dir] [path/to/neurosym-train] > table.jsonl
set -euo pipefail
dir="${1:-runs/darnn-recipe/final}"
bin="${2:-target/release/neurosym-train}"
export RAYON_NUM_THREADS=1
line() { # config seed json-on-stdin
  python3 -c "import json,sys; r=json.load(sys.stdin); r.update(config='$1', seed=$2); print(json.dumps(r))"
}
for h in 8 13; do
  "$bin" eval --dataset jrdb-cafe --model cv --pred-len "$h" --format json | line cv 0
  for f in "$dir"/h"${h}"_*_s*.safetensors; do
    [[ -f "$f" ]] || continue
    stem=$(basename "$f" .safetensors)   # e.g. h8_neurosym-darnn_s0
    config=${stem#"h${h}_"}; config=${config%_s*}
    "$bin" eval --dataset jrdb-cafe --model "$f" --pred-len "$h" --format json | line "$config" "${stem##*_s}"
  done
done
