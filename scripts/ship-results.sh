#!/usr/bin/env bash
# Ships the results table's seed-0 models: copies runs/exp/<scene>_<pred>_<arch>_s0.safetensors
# into models/results/ (a sub-folder: the server serves only models/*.safetensors), then checks
# every shipped file against the table's JSON lines: `neurosym-train eval` on it (scene protocol,
# best of 20, evaluation seed 0, as scripts/exp-table.sh) must give the same ADE/FDE/DE-STD/FDE-STD.
# Usage: scripts/ship-results.sh TABLE.jsonl [path/to/neurosym-train]
#        scripts/ship-results.sh --check TABLE.jsonl [bin]   (check only, copy nothing)
set -euo pipefail
cd "$(dirname "$0")/.."
copy=1
if [[ "${1:-}" == --check ]]; then copy=0; shift; fi
table="$1"
bin="${2:-target/release/neurosym-train}"
export RAYON_NUM_THREADS=1
mkdir -p models/results
if [[ $copy -eq 1 ]]; then
  for f in runs/exp/*_s0.safetensors; do
    cp "$f" "models/results/$(basename "$f").tmp"
    mv "models/results/$(basename "$f").tmp" "models/results/$(basename "$f")"
  done
fi
fail=0 n=0
for f in models/results/*.safetensors; do
  stem=$(basename "$f" .safetensors)        # e.g. zara1_12_neurosym-sgan_s0
  scene=${stem%%_*}; rest=${stem#*_}; pred=${rest%%_*}
  got=$("$bin" eval --model "$f" --dataset "$scene" --pred-len "$pred" --samples 20 --protocol scene \
    --seed 0 --format json | python3 -c "import json,sys; s=json.load(sys.stdin)['scenes']['$scene']; print(json.dumps([s['ade'], s['fde'], s['de_std'], s['fde_std']]))")
  want=$(python3 - "$table" "runs/exp/$stem.safetensors" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
hit = [r for r in rows if r["model"] == sys.argv[2]]
print(json.dumps([hit[0][k] for k in ("ade", "fde", "de_std", "fde_std")]) if hit else "missing")
PY
)
  n=$((n + 1))
  if [[ "$got" == "$want" ]]; then echo "same    $f"; else echo "DIFFERS $f: eval $got, table $want"; fail=1; fi
done
echo "$n shipped models checked against $table"
exit $fail
