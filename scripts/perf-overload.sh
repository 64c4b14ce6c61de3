#!/usr/bin/env bash
# Goodput under 2x overload (docs/performance.md, "Overload at the edge"): for each server binary,
# in alternating rounds, the closed-loop saturation rate (16 in flight, N = 10, K = 20, the
# default model), then an open loop at twice it; the load tester on the same 2 cores. Training
# processes are paused (SIGSTOP) and resumed after.
# Usage: scripts/perf-overload.sh OUT_DIR ROUNDS LABEL=SERVER_BIN [LABEL=SERVER_BIN ...]
set -u
cd "$(dirname "$0")/.."
out=$1; rounds=$2; shift 2; mkdir -p "$out"
pids=$(pgrep -f " train (sgan|darnn) " | tr '\n' ' ')
[ -n "$pids" ] && kill -STOP $pids
L="target/release/neurosym load --format json --agents 10 --samples 20 --duration 8 --warmup 1"
for round in $(seq 1 "$rounds"); do
  for spec in "$@"; do
    label=${spec%%=*}; bin=${spec#*=}
    "$bin" -l tcp/127.0.0.1:7447 > "$out/server-$label.log" 2>&1 & srv=$!
    sleep 5
    $L --concurrency 16 > "$out/$label-r$round-sat.json" 2>>"$out/err.log"
    sat=$(jq '.ok_per_s | floor' "$out/$label-r$round-sat.json")
    $L --rate $((sat * 2)) > "$out/$label-r$round-2x.json" 2>>"$out/err.log"
    kill -TERM $srv; wait $srv
  done
done
[ -n "$pids" ] && kill -CONT $pids
for f in "$out"/*-r*-*.json; do
  printf '%s %s\n' "$(basename "$f" .json)" "$(jq -c '{ok_per_s: (.ok_per_s | floor), sent, errors}' "$f")"
done
