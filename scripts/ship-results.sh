#!/usr/bin/env bash
# Ships a results table's seed-0 models into models/results/ (sub-folders: the server serves only
# models/*.safetensors), then checks every shipped file against its table's JSON lines:
# `neurosym-train eval` on it (scene protocol, best of 20, evaluation seed 0) must give the same
# ADE/FDE/DE-STD/FDE-STD, bit for bit (src/train/tests/shipped_models.rs, which `cargo test` also
# runs; it names each set's tables).
# Usage: scripts/ship-results.sh exp       (runs/exp/*_s0 -> models/results/)
#        scripts/ship-results.sh recipe    (runs/recipe/<scene>_<pred>_recipe[_<arch>]_s0 ->
#                                           models/results/recipe/<scene>_<pred>_<arch>_s0)
#        scripts/ship-results.sh --check   (check only, copy nothing)
set -euo pipefail
cd "$(dirname "$0")/.."
# ship SRC DEST: copy through a temporary name, so a reader sees a whole file or none.
ship() {
  mkdir -p "$(dirname "$2")"
  cp "$1" "$2.tmp"
  mv "$2.tmp" "$2"
}
case "${1:-}" in
  exp) for f in runs/exp/*_s0.safetensors; do ship "$f" "models/results/$(basename "$f")"; done ;;
  recipe)
    # runs/recipe/<scene>_<pred>_recipe[_<arch>]_s0 -> models/results/recipe/<scene>_<pred>_<arch>_s0
    for scene in eth hotel univ zara1 zara2; do
      for pred in 12 8; do
        for arch in neurosym-sgan sgan neurosym-sgan-const gate0.2 gate0.2_4000; do
          src="runs/recipe/${scene}_${pred}_recipe_${arch}_s0.safetensors"
          [[ $arch == neurosym-sgan ]] && src="runs/recipe/${scene}_${pred}_recipe_s0.safetensors"
          if [[ -f "$src" ]]; then ship "$src" "models/results/recipe/${scene}_${pred}_${arch}_s0.safetensors"; fi
        done
      done
    done
    ;;
  --check) ;;
  *) echo "usage: $0 exp|recipe|--check" >&2; exit 2 ;;
esac
# --workspace: the same feature set as the README's test command, so nothing is rebuilt for it.
cargo test --workspace --release --locked --test shipped_models -- --nocapture
