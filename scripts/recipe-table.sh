#!/usr/bin/env bash
# Issue 14: the CV-residual recipe's leave-one-out models beside the baselines, all through
# `neurosym-train eval` (best of 20 where sampled, scene protocol unless PROTOCOL=agent, evaluation
# seed 0). Writes every evaluation as a JSON line (JSONL, default
# runs/recipe/table-<split>-<pred>-<protocol>.jsonl) and prints Markdown from it: ADE/FDE per scene
# with the plain AVG over the scenes that have a model, the mean over the recipe's training seeds,
# then the same for DE-STD/FDE-STD.
# Usage: scripts/recipe-table.sh SPLIT PRED
#   SPLIT: val or test; PRED: 8 or 12.
#   SEEDS (default "0 1 2"): the recipe's training seeds (runs/recipe/{scene}_{pred}_recipe_s{seed}).
#   ARCHS (default "sgan neurosym-sgan-const gate0.2"): the recipe with other architectures (or
#     variants: gate0.2 is NeuroSyM-SGAN with --noise-gate-speed 0.2), seeds SEEDS
#     (runs/recipe/{scene}_{pred}_recipe_{arch}_s{seed}); missing files give "—".
#   SCENES, BIN (the neurosym-train binary), PROTOCOL (scene or agent), JSONL.
#   TABLE_ONLY=1: no evaluation, only the Markdown of an existing JSONL.
#   APPEND=1: keep the JSONL and evaluate only the rows and scenes it does not hold yet (new
#     seeds or architectures beside an earlier run of the same table).
set -euo pipefail
split="$1"
pred="$2"
protocol="${PROTOCOL:-scene}"
bin="${BIN:-target/release/neurosym-train}"
jsonl="${JSONL:-runs/recipe/table-$split-$pred-$protocol.jsonl}"
export RAYON_NUM_THREADS=1
read -r -a scenes <<< "${SCENES:-eth hotel univ zara1 zara2}"
read -r -a seeds <<< "${SEEDS:-0 1 2}"
read -r -a archs <<< "${ARCHS:-sgan neurosym-sgan-const gate0.2}"

# The rows: "name|model (with {scene} and {pred})|samples".
rows=(
  "CV, K = 1|cv|1"
  "CV-S tuned, K = 20|cv|20"
  "released SGAN-20V-20|data/sgan-released/sgan-20v-20/{scene}_{pred}.safetensors|20"
)
for seed in "${seeds[@]}"; do
  rows+=("NeuroSyM-SGAN recipe, seed $seed|runs/recipe/{scene}_{pred}_recipe_s$seed.safetensors|20")
done
for arch in "${archs[@]}"; do
  for seed in "${seeds[@]}"; do
    rows+=("$arch recipe, seed $seed|runs/recipe/{scene}_{pred}_recipe_${arch}_s$seed.safetensors|20")
  done
done

# One JSON line per row and scene whose model exists.
if [[ "${TABLE_ONLY:-0}" == 1 ]]; then
  rows=()
elif [[ "${APPEND:-0}" != 1 ]]; then
  : > "$jsonl"
fi
touch "$jsonl"
for r in "${rows[@]}"; do
  IFS='|' read -r name pattern samples <<< "$r"
  for scene in "${scenes[@]}"; do
    model="${pattern//\{scene\}/$scene}"
    model="${model//\{pred\}/$pred}"
    [[ "$model" == cv || -f "$model" ]] || continue
    if [[ "${APPEND:-0}" == 1 ]] && [[ $(jq -s --arg row "$name" --arg scene "$scene" \
      'any(.[]; .row == $row and .scene == $scene)' "$jsonl") == true ]]; then
      continue
    fi
    "$bin" eval --dataset "$scene" --split "$split" --pred-len "$pred" --protocol "$protocol" \
      --samples "$samples" --model "$model" --format json 2>/dev/null |
      jq -c --arg row "$name" --arg model "$model" --arg scene "$scene" --arg split "$split" \
        --arg protocol "$protocol" --argjson pred "$pred" --argjson samples "$samples" \
        '.scenes[$scene] + {row: $row, model: $model, scene: $scene, split: $split, pred: $pred,
          protocol: $protocol, samples: $samples}' >> "$jsonl"
  done
done

# Markdown from the JSON lines: one table of KEY1/KEY2 (ade/fde or de_std/fde_std).
table() {
  jq -rs --arg k1 "$1" --arg k2 "$2" --arg title "$3" --arg scenes "${scenes[*]}" '
    def f: . * 1000 | round / 1000 | tostring | if test("\\.") then . else . + ".0" end
      | (split(".") | .[0] + "." + (.[1] + "000")[0:3]);
    def cell($rs; $s): [$rs[] | select(.scene == $s)] as $m
      | if ($m | length) == 0 then null
        else {a: ($m | map(.[$k1]) | add / length), b: ($m | map(.[$k2]) | add / length)} end;
    def line($name; $rs): [($scenes | split(" "))[] as $s | cell($rs; $s)] as $cells
      | [$cells[] | select(. != null)] as $have
      | "| \($name) | "
        + ([$cells[] | if . == null then "—" else "\(.a | f)/\(.b | f)" end] | join(" | "))
        + " | "
        + (if ($have | length) == 0 then "—"
           else "\($have | map(.a) | add / length | f)/\($have | map(.b) | add / length | f) (\($have | length))" end)
        + " |";
    . as $all
    | ($scenes | split(" ")) as $sc
    | "| \($title) | " + ($sc | map(ascii_upcase) | join(" | ")) + " | AVG (scenes) |",
      "|---|" + ($sc | map("---|") | join("")) + "---|",
      ((reduce ($all[] | .row) as $r ([]; if any(.[]; . == $r) then . else . + [$r] end))[] as $name
        | line($name; [$all[] | select(.row == $name)])),
      ($all | map(.row | select(test(" recipe, seed [0-9]+$")) | sub(", seed [0-9]+$"; ""))
        | reduce .[] as $r ([]; if any(.[]; . == $r) then . else . + [$r] end))[] as $variant
        | [$all[] | select(.row | startswith($variant + ", seed"))] as $seeded
        | ($seeded | map(.row) | unique | length) as $n
        | if $n > 1 then line("\($variant), mean of \($n) seeds"; $seeded) else empty end
  ' "$jsonl"
}

table ade fde "model ($split, pred $pred, $protocol; ADE/FDE, m)"
echo
table de_std fde_std "model ($split, pred $pred, $protocol; DE-STD/FDE-STD, m)"
echo
python3 "$(dirname "$0")/paired-recipe.py" "$jsonl"
