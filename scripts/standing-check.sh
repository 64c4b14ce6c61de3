#!/usr/bin/env bash
# Issue 14's standing-person check: how far from its last observed position does each of the 20
# samples of every agent of examples/scene-crossing.json end after 12 steps (4.8 s)? `ped-waiting`
# stands still. Starts a real neurosym-server (peer mode, a private TCP endpoint) on the given model
# files and asks it with `neurosym predict --format json`, and for `cv` (CV-S at K = 20).
# Usage: scripts/standing-check.sh NAME=FILE... (e.g. default=models/default.safetensors)
#   BIN_DIR: the binaries (default target/release).
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${BIN_DIR:-target/release}"
work="$(mktemp -d)"
trap 'kill "${server:-0}" 2>/dev/null || true; wait 2>/dev/null || true; rm -rf "$work"' EXIT
mkdir -p "$work/models"
names=(cv)
for spec in "$@"; do
  cp "${spec#*=}" "$work/models/${spec%%=*}.safetensors"
  names+=("${spec%%=*}")
done
port=$((20000 + RANDOM % 20000))
RAYON_NUM_THREADS=1 "$bin/neurosym-server" --models-dir "$work/models" --workers 1 -m peer \
  -l "tcp/127.0.0.1:$port" --no-multicast-scouting > "$work/server.log" 2>&1 &
server=$!
client=(-m peer -e "tcp/127.0.0.1:$port" --no-multicast-scouting --timeout-ms 10000)
for _ in $(seq 1 120); do
  n=$("$bin/neurosym" models --format json "${client[@]}" 2>/dev/null | jq '[.models[]] | length' 2>/dev/null || echo 0)
  [[ "$n" -ge "${#names[@]}" ]] && break
  sleep 0.5
done
echo "| model | agent | samples | median end distance (m) | max end distance (m) |"
echo "|---|---|---:|---:|---:|"
for m in "${names[@]}"; do
  "$bin/neurosym" predict --scene examples/scene-crossing.json --model "$m" --samples 20 \
    --format json "${client[@]}" |
    jq -r --arg m "$m" --slurpfile scene examples/scene-crossing.json '
      ($scene[0].agents | map({key: .id, value: .history[-1]}) | from_entries) as $last
      | .. | objects | select(has("agents")) | .agents[] | select(has("samples"))
      | .id as $id | [.samples[] | .[-1]
          | [.[0] - $last[$id].x, .[1] - $last[$id].y] | (.[0] * .[0] + .[1] * .[1] | sqrt)] | sort
      | "| \($m) | \($id) | \(length) | \((.[(length - 1) / 2 | floor] + .[length / 2 | floor]) / 2 * 100 | round / 100) | \(.[-1] * 100 | round / 100) |"'
done
