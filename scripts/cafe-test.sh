#!/usr/bin/env bash
# Issue 26, the café's held-out table: scores models through a real neurosym-server (peer mode, a
# private TCP endpoint, no scouting) on the JRDB café's test windows (the last 10 % in time;
# `neurosym score --split test`), per scene (joint samples, best of 20) and per person (modes at
# K = 1, 6, 10, 20 from the server's M draws, with MR and brier-minFDE), at pred 12.
# Usage: scripts/cafe-test.sh [BIN_DIR]    (default target/release; the output is Markdown)
#   MODELS_EXTRA: more model files to serve, as name=path pairs (space-separated).
#   SPLIT: the café split to score (default test; val for a check made on val).
#   CV_SPREAD: "ANGLE SPEED" for the served `cv` (default: the server's, tuned for the scene
#   protocol at pred 12; "15 0.25" is the agent protocol's tuning, docs/results.md).
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${1:-target/release}"
split="${SPLIT:-test}"
tracks=data/jrdb/bytes-cafe-2019-02-07_0.csv
work="$(mktemp -d)"
trap 'kill "${server:-0}" 2>/dev/null || true; wait 2>/dev/null || true; rm -rf "$work"' EXIT
mkdir -p "$work/models"
cp models/default.safetensors "$work/models/default.safetensors"
# The released SGAN-20V-20: on the café, the univ_12 checkpoint (issue 26's table).
cp data/sgan-released/sgan-20v-20/univ_12.safetensors "$work/models/sgan-20v-20-univ-12.safetensors"
names="default"
for pair in ${MODELS_EXTRA:-}; do
  cp "${pair#*=}" "$work/models/${pair%%=*}.safetensors"
  names+=",${pair%%=*}"
done
port=$((20000 + RANDOM % 20000))
zenoh=(-m peer -l "tcp/127.0.0.1:$port" --no-multicast-scouting)
cv=()
if [[ -n "${CV_SPREAD:-}" ]]; then
  read -r angle speed <<< "$CV_SPREAD"
  cv=(--cv-angle-std-deg "$angle" --cv-speed-std "$speed")
fi
RAYON_NUM_THREADS=1 "$bin/neurosym-server" --models-dir "$work/models" --workers 1 "${cv[@]}" "${zenoh[@]}" \
  > "$work/server.log" 2>&1 &
server=$!
client=(-m peer -e "tcp/127.0.0.1:$port" --no-multicast-scouting --timeout-ms 20000)
wanted=$(( $(ls "$work/models" | wc -l) + 3 )) # the files plus cv, fan, speed-fan
for _ in $(seq 1 120); do
  n=$("$bin/neurosym" models --format json "${client[@]}" 2>/dev/null | jq '[.models[]] | length' 2>/dev/null || echo 0)
  [[ "$n" -ge "$wanted" ]] && break
  sleep 0.5
done
"$bin/neurosym" models "${client[@]}"
echo
models="$names,sgan-20v-20-univ-12,cv,fan,speed-fan"
"$bin/neurosym" score --tracks "$tracks" --tracks-format jrdb --split "$split" --pred-len 12 \
  --samples 1 --models cv "${client[@]}"
echo
"$bin/neurosym" score --tracks "$tracks" --tracks-format jrdb --split "$split" --pred-len 12 \
  --samples 20 --modes 1,6,10,20 --models "$models" "${client[@]}"
