#!/usr/bin/env bash
# The cost of per-person modes through the server (docs/performance.md, "Crowds"): closed loop, 16
# in flight, N = 10 agents, the default model, for each server binary given in alternating rounds:
# joint samples only (K = 20) against modes K = 6 from M = 200 draws (the default), M = 100 and M = 50.
# Training processes are paused (SIGSTOP) and resumed after.
# Usage: scripts/perf-modes.sh OUT_DIR ROUNDS LABEL=SERVER_BIN [LABEL=SERVER_BIN ...]
set -u
cd "$(dirname "$0")/.."
. scripts/ab-servers.sh
out=$1; rounds=$2; shift 2
L="target/release/neurosym load --format json --duration 5 --warmup 1 --agents ${AGENTS:-10} --concurrency 16"
runs() { # label round
  $L --samples 20 > "$out/$1-r$2-k20.json" 2>>"$out/err.log"
  $L --modes 6 > "$out/$1-r$2-modes6-m200.json" 2>>"$out/err.log"
  $L --modes 6 --draws 100 > "$out/$1-r$2-modes6-m100.json" 2>>"$out/err.log"
  $L --modes 6 --draws 50 > "$out/$1-r$2-modes6-m50.json" 2>>"$out/err.log"
}
ab_servers "$out" "$rounds" runs "$@"
scripts/ab-table.py modes "$out"
