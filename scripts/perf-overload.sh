#!/usr/bin/env bash
# Goodput under 2x overload (docs/performance.md, "Overload at the edge"): for each server binary,
# in alternating rounds, the closed-loop saturation rate (16 in flight, N = 10, K = 20, the
# default model), then an open loop at twice it; the load tester on the same 2 cores. Training
# processes are paused (SIGSTOP) and resumed after.
# Usage: scripts/perf-overload.sh OUT_DIR ROUNDS LABEL=SERVER_BIN [LABEL=SERVER_BIN ...]
set -u
cd "$(dirname "$0")/.."
. scripts/ab-servers.sh
out=$1; rounds=$2; shift 2
L="target/release/neurosym load --format json --agents 10 --samples 20 --duration 8 --warmup 1"
runs() { # label round
  local sat
  $L --concurrency 16 > "$out/$1-r$2-sat.json" 2>>"$out/err.log"
  sat=$(jq '.ok_per_s | floor' "$out/$1-r$2-sat.json")
  $L --rate $((sat * 2)) > "$out/$1-r$2-2x.json" 2>>"$out/err.log"
}
ab_servers "$out" "$rounds" runs "$@"
for f in "$out"/*-r*-*.json; do
  printf '%s %s\n' "$(basename "$f" .json)" "$(jq -c '{ok_per_s: (.ok_per_s | floor), sent, errors}' "$f")"
done
