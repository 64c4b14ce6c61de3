#!/usr/bin/env bash
# Issue 14: the CV-residual recipe's leave-one-out models beside the baselines, all through
# `neurosym-train eval` (best of 20 where sampled, scene protocol unless PROTOCOL=agent, seed 0).
# Prints a Markdown table of ADE/FDE per scene and the plain AVG over the scenes that have a model.
# Usage: scripts/recipe-table.sh SPLIT PRED [MODEL_PATTERN]
#   SPLIT: val or test; PRED: 8 or 12; MODEL_PATTERN: the recipe's files with {scene} and {pred}
#   (default runs/recipe/{scene}_{pred}_recipe_s0.safetensors).
set -euo pipefail
split="$1"
pred="$2"
default_pattern='runs/recipe/{scene}_{pred}_recipe_s0.safetensors'
pattern="${3:-$default_pattern}"
protocol="${PROTOCOL:-scene}"
bin="${BIN:-target/release/neurosym-train}"
export RAYON_NUM_THREADS=1
read -r -a scenes <<< "${SCENES:-eth hotel univ zara1 zara2}"

# ade/fde of one eval run on one scene, "a.aaa/f.fff"
score() {
  local scene="$1"
  shift
  "$bin" eval --dataset "$scene" --split "$split" --pred-len "$pred" --protocol "$protocol" \
    --format json "$@" 2>/dev/null |
    jq -r --arg s "$scene" '.scenes[$s] | "\(.ade) \(.fde)"' | { read -r a f; printf '%.3f/%.3f' "$a" "$f"; }
}

row() {
  local name="$1"
  shift
  local line="| $name |" sa=0 sf=0 n=0 v
  for scene in "${scenes[@]}"; do
    local args=()
    for a in "$@"; do args+=("${a//\{scene\}/$scene}"); done
    args=("${args[@]//\{pred\}/$pred}")
    local file=""
    for a in "${args[@]}"; do [[ "$a" == *.safetensors ]] && file="$a"; done
    if [[ -n "$file" && ! -f "$file" ]]; then
      line+=" — |"
      continue
    fi
    v=$(score "$scene" "${args[@]}")
    line+=" $v |"
    sa=$(echo "$sa + ${v%/*}" | bc -l)
    sf=$(echo "$sf + ${v#*/}" | bc -l)
    n=$((n + 1))
  done
  if [[ $n -gt 0 ]]; then
    line+=" $(printf '%.3f/%.3f' "$(echo "$sa / $n" | bc -l)" "$(echo "$sf / $n" | bc -l)") ($n) |"
  fi
  echo "$line"
}

header="| model ($split, pred $pred, $protocol) |"
rule="|---|"
for scene in "${scenes[@]}"; do
  header+=" ${scene^^} |"
  rule+="---|"
done
echo "$header AVG (scenes) |"
echo "$rule---|"
row "CV, K = 1" --model cv --samples 1
row "CV-S tuned, K = 20" --model cv --samples 20
row "released SGAN-20V-20" --model "data/sgan-released/sgan-20v-20/{scene}_{pred}.safetensors" --samples 20
row "CV-residual recipe, seed 0" --model "$pattern" --samples 20
