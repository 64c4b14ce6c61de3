#!/usr/bin/env bash
# Runs the training jobs of a plan file, resuming any that were interrupted and skipping those whose
# model file already exists. Several instances may share one plan (one per core): each job is taken
# under a lock (flock on <out>.lock), so two runners never train the same model. The plan is re-read
# after every job, so lines appended while it runs are picked up.
#
# Plan lines (blank lines and # comments ignored):
#   <out.safetensors> <arch> <dataset> <pred_len> <seed> <qtc_threshold> <iterations> [extra train flags...]
# Usage: scripts/train-plan.sh PLAN [path/to/neurosym-train]
set -euo pipefail
plan="$1"
bin="${2:-target/release/neurosym-train}"
export RAYON_NUM_THREADS=1

# Trains one plan line under its lock; returns 0 if it trained, 1 if the job was taken or done.
run_job() {
  local out="$1" arch="$2" dataset="$3" pred="$4" seed="$5" q="$6" iters="$7"
  shift 7
  mkdir -p "$(dirname "$out")"
  exec 9>"$out.lock"
  if ! flock -n 9; then
    exec 9>&-
    return 1
  fi
  if [[ -f "$out" ]]; then
    exec 9>&-
    return 1
  fi
  local resume=()
  [[ -f "$out.run/checkpoint.safetensors" ]] && resume=(--resume)
  echo "$(date -u +%FT%TZ) train $out ${resume[*]}"
  local rc=0
  "$bin" train --arch "$arch" --dataset "$dataset" --pred-len "$pred" --seed "$seed" \
    --qtc-threshold "$q" --iterations "$iters" --out "$out" --quiet "$@" "${resume[@]}" || rc=$?
  exec 9>&-
  rm -f "$out.lock"
  if [[ $rc -ne 0 ]]; then
    echo "$(date -u +%FT%TZ) FAILED ($rc) $out" >&2
    exit "$rc"
  fi
  return 0
}

while true; do
  trained=0
  while read -r out arch dataset pred seed q iters extra; do
    [[ -z "${out:-}" || "$out" == \#* ]] && continue
    [[ -f "$out" ]] && continue
    # shellcheck disable=SC2086
    if run_job "$out" "$arch" "$dataset" "$pred" "$seed" "$q" "$iters" ${extra:-}; then
      trained=1
      break
    fi
  done < "$plan"
  [[ $trained -eq 1 ]] || break
done
echo "$(date -u +%FT%TZ) plan $plan: nothing left to take"
