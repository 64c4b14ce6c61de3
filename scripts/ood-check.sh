#!/usr/bin/env bash
# Issue 14, item 5: does the shipped default beat constant velocity and the released SGAN-20V-20 on
# trajectories from outside ETH/UCY? Starts a real neurosym-server (peer mode, a private TCP
# endpoint, no scouting) on a temporary models folder holding models/default.safetensors (and
# models/default-8 when it exists) and the five released SGAN-20V-20 generators, then scores every
# model with `neurosym score` on the JRDB café (data/jrdb: a robot's view of a café, 2.5 Hz, never
# used to train or choose any SGAN-family model) through that server, at pred 12 and pred 8.
# Usage: scripts/ood-check.sh [BIN_DIR]   (default target/release; the output is Markdown)
#   DEFAULT_MODEL: the file served as `default` (default models/default.safetensors);
#   DEFAULT8_MODEL: the file served as `default-8` (default models/default-8.safetensors).
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${1:-target/release}"
tracks=data/jrdb/bytes-cafe-2019-02-07_0.csv
work="$(mktemp -d)"
trap 'kill "${server:-0}" 2>/dev/null || true; wait 2>/dev/null || true; rm -rf "$work"' EXIT
mkdir -p "$work/models"
cp "${DEFAULT_MODEL:-models/default.safetensors}" "$work/models/default.safetensors"
default8="${DEFAULT8_MODEL:-models/default-8.safetensors}"
[[ -f "$default8" ]] && cp "$default8" "$work/models/default-8.safetensors"
for pred in 12 8; do
  for scene in eth hotel univ zara1 zara2; do
    cp "data/sgan-released/sgan-20v-20/${scene}_${pred}.safetensors" \
      "$work/models/sgan-20v-20-${scene}-${pred}.safetensors"
  done
done
port=$((20000 + RANDOM % 20000))
zenoh=(-m peer -l "tcp/127.0.0.1:$port" --no-multicast-scouting)
RAYON_NUM_THREADS=1 "$bin/neurosym-server" --models-dir "$work/models" --workers 1 "${zenoh[@]}" \
  > "$work/server.log" 2>&1 &
server=$!
client=(-m peer -e "tcp/127.0.0.1:$port" --no-multicast-scouting --timeout-ms 10000)
models_wanted=$(ls "$work/models" | wc -l)
for _ in $(seq 1 120); do
  n=$("$bin/neurosym" models --format json "${client[@]}" 2>/dev/null | jq '[.models[]] | length' 2>/dev/null || echo 0)
  [[ "$n" -gt "$models_wanted" ]] && break # the files plus cv
  sleep 0.5
done
"$bin/neurosym" models "${client[@]}"
echo
for pred in 12 8; do
  default=default
  [[ $pred == 8 && -f "$work/models/default-8.safetensors" ]] && default=default-8
  sgan=$(for s in eth hotel univ zara1 zara2; do printf 'sgan-20v-20-%s-%s,' "$s" "$pred"; done)
  "$bin/neurosym" score --tracks "$tracks" --tracks-format jrdb --pred-len "$pred" --samples 1 \
    --models cv "${client[@]}"
  "$bin/neurosym" score --tracks "$tracks" --tracks-format jrdb --pred-len "$pred" --samples 20 \
    --models "$default,cv,${sgan%,}" "${client[@]}" | tail -n +4
  echo
done
