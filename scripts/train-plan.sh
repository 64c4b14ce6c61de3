#!/usr/bin/env bash
# Runs the training jobs of a plan file, resuming any that were interrupted and skipping those whose
# model file already exists. Several instances may share one plan (one per core): each job is taken
# under a lock (flock on <out>.lock), so two runners never train the same model. The plan is re-read
# after every job, so lines appended while it runs are picked up.
#
# Plan lines (blank lines and # comments ignored):
#   <out.safetensors> <arch> <dataset> <pred_len> <seed> <qtc_threshold> <iterations> [extra train flags...]
# The arch picks the subcommand: `train darnn` for darnn / neurosym-darnn, else `train sgan`; the
# extra flags are that subcommand's (docs/training.md, docs/darnn.md).
# Usage: scripts/train-plan.sh PLAN [path/to/neurosym-train]
set -euo pipefail
plan="$1"
bin="${2:-target/release/neurosym-train}"
export RAYON_NUM_THREADS=1

# A binary from before the `train sgan|darnn` subcommands (e.g. a frozen runs/bin/ one) takes the
# old spelling: no subcommand, and the DA-RNN flags named --darnn-*.
old_spelling=0
"$bin" train sgan --help >/dev/null 2>&1 || old_spelling=1

# The train subcommand and flags of one plan line: args <arch> [extra flags...].
train_words() {
  local arch="$1" family=sgan f
  shift
  [[ "$arch" == darnn || "$arch" == neurosym-darnn ]] && family=darnn
  if [[ $old_spelling -eq 0 ]]; then
    echo "$family --arch $arch $*"
    return
  fi
  local words="--arch $arch"
  for f in "$@"; do
    case "$family:$f" in
      darnn:--batch-size | darnn:--epochs | darnn:--lr | darnn:--lr-decay | darnn:--decay-every | \
        darnn:--clip | darnn:--hidden | darnn:--no-input-attention | darnn:--radius | \
        darnn:--n-star | darnn:--obs-len) words+=" --darnn-${f#--}" ;;
      *) words+=" $f" ;;
    esac
  done
  echo "$words"
}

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
  local words
  read -r -a words <<< "$(train_words "$arch" "$@")"
  "$bin" train "${words[@]}" --dataset "$dataset" --pred-len "$pred" --seed "$seed" \
    --qtc-threshold "$q" --iterations "$iters" --out "$out" --quiet "${resume[@]}" || rc=$?
  exec 9>&-
  rm -f "$out.lock"
  if [[ $rc -ne 0 ]]; then
    echo "$(date -u +%FT%TZ) FAILED ($rc) $out" >&2
    exit "$rc"
  fi
  # The model file is written: the checkpoint only served to resume, and a tracked one (runs/ood)
  # should not outlive its run.
  rm -f "$out.run/checkpoint.safetensors"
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
